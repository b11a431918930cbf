// tetvr render MESH: render one view to PNG / NPY, with a stats file.
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tetvr/renderer.hpp"

namespace tetvr::cli {

void parseSize(const std::string& s, int& w, int& h) {
  auto x = s.find_first_of("xX");
  try {
    if (x == std::string::npos) throw 0;
    size_t a = 0, b = 0;
    w = std::stoi(s.substr(0, x), &a);
    h = std::stoi(s.substr(x + 1), &b);
    if (a != x || b != s.size() - x - 1) throw 0;
  } catch (...) {
    throw InputError("--size '" + s + "': expected WxH, e.g. 512x512");
  }
  if (w < 1 || h < 1 || w > 32768 || h > 32768) throw InputError("--size " + s + ": each side must lie in [1, 32768]");
}

void addRender(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Render a mesh to an image");
  struct Opts {
    std::string mesh, field, tf, camera, view = "iso", size = "512x512", out = "tetvr.png", raw, stats;
    double zoom = 1.0, early = 0.999;
    bool parallel = false, mergePoints = false, tfRescale = false;
    int regions = 64;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("mesh", o->mesh, "Mesh file (.vtk, .vtu, .off)")->required();
  cmd->add_option("--field", o->field, "Point or cell array to render (default: the first point array)");
  cmd->add_flag("--merge-points", o->mergePoints, "Merge coincident points (makes seams interior)");
  cmd->add_option("--tf", o->tf, "Transfer function JSON (tetvr or ParaView preset format)");
  cmd->add_flag("--tf-rescale", o->tfRescale, "Map the transfer function's own range onto the field's range");
  cmd->add_option("--camera", o->camera, "Camera JSON (VTK conventions)");
  cmd->add_option("--view", o->view, "View preset: +x -x +y -y +z -z iso")->capture_default_str();
  cmd->add_option("--zoom", o->zoom, "Magnify about the focal point")->capture_default_str();
  cmd->add_flag("--parallel", o->parallel, "Orthographic projection for view presets");
  cmd->add_option("--size", o->size, "Image size WxH")->capture_default_str();
  cmd->add_option("--out", o->out, "PNG output (composited over the background)")->capture_default_str();
  cmd->add_option("--raw", o->raw, "NPY output: float32 (H, W, 4) premultiplied RGBA of the volume alone");
  cmd->add_option("--stats", o->stats, "Stats JSON output");
  cmd->add_option("--regions", o->regions, "k-d tree regions")->capture_default_str();
  cmd->add_option("--early-termination", o->early,
                  "Opacity at which a run hides what lies behind it (1 disables; max error 1 - value)")
      ->capture_default_str();
  cmd->callback([o] {
    int W, H;
    parseSize(o->size, W, H);
    if (!(o->early > 0 && o->early <= 1)) throw InputError("--early-termination must lie in (0, 1]");
    if (o->regions < 1) throw InputError("--regions must be at least 1");
    TetrahedralizeOptions topt{o->field, o->mergePoints};
    TetrahedralizeReport rep;
    TetMesh mesh = loadTetMesh(o->mesh, topt, &rep);
    if (rep.fieldFromCells)
      std::cerr << "tetvr: note: cell array '" << rep.field << "' converted to point data by averaging\n";
    if (rep.fieldIsMagnitude) std::cerr << "tetvr: note: vector array '" << rep.field << "' rendered as its magnitude\n";
    Bounds b = mesh.bounds();
    TransferFunction tf = o->tf.empty() ? defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal())
                                        : loadTransferFunction(o->tf);
    if (o->tfRescale) tf.rescale(mesh.scalarMin, mesh.scalarMax);
    if (tf.unitDistance <= 0) tf.unitDistance = b.diagonal() / 10.0;
    Camera cam = o->camera.empty() ? presetCamera(o->view, b, o->parallel, double(W) / H) : loadCamera(o->camera);
    if (o->zoom != 1.0) cam.zoom(o->zoom);
    size_t cells = mesh.cells.size();
    RenderOptions ropt;
    ropt.width = W, ropt.height = H, ropt.regions = o->regions, ropt.earlyTermination = o->early;
    Renderer renderer(std::move(mesh), ropt);
    FrameStats st;
    Image img = renderer.render(cam, tf, &st);
    if (!o->out.empty()) writePng(o->out, img, tf.background);
    if (!o->raw.empty()) writeNpy(o->raw, img);
    if (!o->stats.empty()) {
      nlohmann::json j;
      j["mesh"] = o->mesh;
      j["field"] = rep.field;
      j["cells"] = cells;
      j["input_cells"] = rep.inputCells;
      j["skipped_cells"] = {{"zero_volume", rep.zeroVolume}, {"lower_dimensional", rep.lowerDimensional}};
      j["inverted_cells"] = rep.inverted;
      j["merged_points"] = rep.mergedPoints;
      j["image"] = {W, H};
      j["camera"] = cam.toJson();
      j["transfer_function"] = tf.toJson();
      j["frame"] = {{"cells_visited", st.cells}, {"cells_culled", st.culledCells}, {"cells_clipped", st.clippedCells},
                    {"regions_culled", st.culledRegions}, {"segments", st.segments}, {"merges", st.merges},
                    {"dropped", st.dropped}, {"composited", st.composited}, {"peak_unmerged_runs", st.peakRuns},
                    {"time_s", st.seconds}, {"project_s", st.projectSeconds}, {"scan_merge_s", st.scanSeconds},
                    {"composite_s", st.compositeSeconds}};
      j["peak_memory_bytes"] = peakResidentBytes();
      std::ofstream out(o->stats);
      if (!out) throw InputError(o->stats + ": cannot write stats");
      out << j.dump(2) << "\n";
    }
    std::cerr << "tetvr: " << cells << " cells, " << st.segments << " segments, " << st.merges << " merges, "
              << st.seconds << " s\n";
  });
}

}  // namespace tetvr::cli
