// tetvr render MESH...: one or several views of one mesh, several fields of
// it, or a time series (several files or a .pvd collection), on one process
// or under mpiexec. Plain files are read by rank 0 and scattered round
// robin; the pieces of a .pvtu are read by the ranks they belong to. Rank 0
// writes the images and the stats. Built on the public API alone.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli_world.hpp"
#include "commands.hpp"
#include "surface_options.hpp"
#include "tetvr/mesh_share.hpp"
#include "tetvr/output_guard.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/stats.hpp"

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

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

namespace {

// A library error about a setting, in the CLI's words (the flag's name).
std::string flagMessage(std::string msg) {
  static const std::pair<const char*, const char*> kFlags[] = {
      {"regions", "--regions"},           {"buffer depth", "--buffer-depth"},         {"buffers", "--buffers"},
      {"poll interval", "--poll-interval"}, {"sync interval", "--sync-interval"},     {"interleave", "--interleave"},
      {"early termination", "--early-termination"}, {"image size", "--size"}, {"threads", "--threads"},
      {"band rows", "--band-rows"}, {"simd", "--simd"}};
  for (auto [lib, flag] : kFlags)
    if (msg.rfind(lib, 0) == 0) return flag + msg.substr(std::string(lib).size());
  return msg;
}

// A test's fault injection (tetvr::failPoint): read, distribute, frame
// (before the second frame, the others already in it).
void failAt(const char* stage, Transport& world) { failPoint(stage, world.rank()); }

std::string frameName(const std::string& path, int frame, int frames) {
  if (frames <= 1 || path.empty()) return path;
  char num[16];
  std::snprintf(num, sizeof num, "_%03d", frame);
  auto dot = path.find_last_of('.');
  auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + num;
  return path.substr(0, dot) + num + path.substr(dot);
}

// Rotates the camera about the focal point around the view-up axis.
Camera orbit(const Camera& c, double angle) {
  Vec3 axis = normalize(c.viewUp), d = c.position - c.focalPoint;
  double cs = std::cos(angle), sn = std::sin(angle);
  Vec3 r = cs * d + sn * cross(axis, d) + (dot(axis, d) * (1 - cs)) * axis;
  Camera o = c;
  o.position = c.focalPoint + r;
  return o;
}

// --depth-in and --color-in: the opaque layer of every frame (tetvr/surfaces.hpp).
OpaqueLayer loadOpaqueLayer(const std::string& depthPath, const std::string& colorPath, int W, int H) {
  std::vector<long> shape;
  std::vector<float> d = readNpyFloats(depthPath, shape);
  const std::string want = "(" + std::to_string(H) + ", " + std::to_string(W);
  if (shape.size() != 2 || shape[0] != H || shape[1] != W)
    throw InputError(depthPath + ": --depth-in must be float32 of shape " + want + ") for --size " + std::to_string(W) +
                     "x" + std::to_string(H));
  OpaqueLayer layer(W, H);
  for (size_t p = 0; p < d.size(); ++p) {
    if (!(d[p] >= 0))
      throw InputError(depthPath + ": --depth-in value " + std::to_string(d[p]) + " at row " + std::to_string(p / size_t(W)) +
                       ", column " + std::to_string(p % size_t(W)) + ": expected a distance >= 0, or inf for no surface");
    layer.distance[p] = d[p];
  }
  if (!colorPath.empty()) {
    layer.rgba = readNpyFloats(colorPath, shape);
    if (shape.size() != 3 || shape[0] != H || shape[1] != W || shape[2] != 4)
      throw InputError(colorPath + ": --color-in must be float32 of shape " + want + ", 4) for --size " +
                       std::to_string(W) + "x" + std::to_string(H));
    for (size_t i = 0; i < layer.rgba.size(); ++i)
      if (!std::isfinite(layer.rgba[i]))
        throw InputError(colorPath + ": --color-in value " + std::to_string(layer.rgba[i]) + " at row " +
                         std::to_string(i / 4 / size_t(W)) + ", column " + std::to_string(i / 4 % size_t(W)) +
                         ": expected finite premultiplied RGBA");
  }
  return layer;
}

}  // namespace

void addRender(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Render a mesh to images (run under mpiexec for P ranks)");
  struct Opts {
    std::vector<std::string> meshes;
    std::string field, q, tf, camera, view = "iso", size = "512x512", out = "tetvr.png", raw, stats;
    std::string depthIn, colorIn, depthOut;
    double depthOutOpacity = 0.5;
    std::string interleave = "scanline", distribution = "auto", simd = "auto";
    double zoom = 1.0, early = 0.999999;
    bool parallel = false, mergePoints = false, splitCells = false, tfRescale = false, table = true, cellToPoint = false, legend = false;
    int regions = 64, depth = -1, buffers = 2, poll = 16, sync = 1000, orbit = 0, threads = 0, bandRows = 0;
    SurfaceOptions surfaces;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("mesh", o->meshes,
                  "Mesh file(s) (.vtk, .vtu, .pvtu, .off, a PLOT3D grid): several files, or a .pvd collection, are a time series")
      ->required();
  cmd->add_option("--q", o->q,
                  "PLOT3D solution file(s) for a PLOT3D grid given as the mesh, comma-separated: a time series");
  cmd->add_option("--field", o->field,
                  "Point or cell array(s) to render, comma-separated (default: the first point array)");
  cmd->add_flag("--cell-to-point", o->cellToPoint,
                "Average a cell array onto the points (default: render cell data constant per cell)");
  cmd->add_flag("--merge-points", o->mergePoints, "Merge coincident points (makes seams interior)");
  cmd->add_flag("--split-cells", o->splitCells,
                "Split hexahedra, voxels, wedges and pyramids into tetrahedra (default: each rendered with its own "
                "interpolation)");
  cmd->add_option("--tf", o->tf, "Transfer function JSON (tetvr or ParaView preset format)");
  cmd->add_flag("--tf-rescale", o->tfRescale, "Map the transfer function's own range onto the field's range");
  cmd->add_option("--camera", o->camera, "Camera JSON (VTK conventions)");
  cmd->add_option("--view", o->view, "View preset(s), comma-separated: +x -x +y -y +z -z iso")->capture_default_str();
  cmd->add_option("--orbit", o->orbit, "Render N frames orbiting the scene about the view-up axis");
  cmd->add_option("--zoom", o->zoom, "Magnify about the focal point")->capture_default_str();
  cmd->add_flag("--parallel", o->parallel, "Orthographic projection for view presets");
  cmd->add_option("--size", o->size, "Image size WxH")->capture_default_str();
  cmd->add_option("--out", o->out, "PNG output (composited over the background); frames get _NNN")->capture_default_str();
  cmd->add_flag("--legend", o->legend,
                "Draw the colour legend on the PNG: the colour bar, the opacity curve, the field's name and range");
  cmd->add_option("--raw", o->raw, "NPY output: float32 (H, W, 4) premultiplied RGBA of the volume alone");
  cmd->add_option("--depth-in", o->depthIn,
                  "NPY float32 (H, W): distance along each pixel's ray (from the camera plane with --parallel) to an "
                  "opaque surface, inf for none; the rays stop there (every frame)");
  cmd->add_option("--color-in", o->colorIn,
                  "NPY float32 (H, W, 4): premultiplied RGBA of the --depth-in surfaces (default: opaque black)");
  cmd->add_option("--depth-out", o->depthOut,
                  "NPY float32 (H, W) output: distance along each ray at which the opacity first reaches "
                  "--depth-out-opacity, inf if never; frames get _NNN");
  cmd->add_option("--depth-out-opacity", o->depthOutOpacity, "Opacity threshold of --depth-out, in (0, 1]")
      ->capture_default_str();
  cmd->add_option("--stats", o->stats, "Stats JSON output");
  cmd->add_option("--regions", o->regions, "k-d tree regions")->capture_default_str();
  cmd->add_option("--interleave", o->interleave, "Image partition over ranks: scanline or pixel")->capture_default_str();
  cmd->add_option("--distribution", o->distribution,
                  "Cells over ranks: auto (round robin for a plain file, as read for pieces), round-robin or as-read")
      ->capture_default_str();
  cmd->add_option("--buffer-depth", o->depth, "Segments per message buffer (default: 4000 / P, within [64, 4000])");
  cmd->add_option("--buffers", o->buffers, "Message buffers per destination")->capture_default_str();
  cmd->add_option("--poll-interval", o->poll, "Cells scan-converted between polls for arrived buffers")->capture_default_str();
  cmd->add_option("--sync-interval", o->sync,
                  "Cells per rank between checkpoints that keep the ranks in step (0: none)")
      ->capture_default_str();
  cmd->add_option("--early-termination", o->early,
                  "Opacity at which a run hides what lies behind it (1 disables; max error 1 - value)")
      ->capture_default_str();
  cmd->add_option("--threads", o->threads,
                  "Threads per rank (default: $TETVR_THREADS, else the CPUs this process may run on)");
  cmd->add_option("--simd", o->simd,
                  "Span kernels' instruction set: auto, scalar, sse2, avx2, avx512 (the same image on every one)")
      ->capture_default_str();
  cmd->add_option("--band-rows", o->bandRows, "Image rows per thread band (default: about 8 bands per thread, 4-64 rows)");
  o->surfaces.addTo(cmd);
  cmd->add_flag("!--no-table", o->table, "Do not print the per-component time table at the end");
  cmd->callback([o] {
    Transport& world = cli::world();
    const bool root = world.rank() == 0;
    // Settings are checked on every rank alike, so rank 0's outcome is every
    // rank's (shared: every rank exits cleanly, rank 0 says why); library
    // errors name the setting, the CLI names the flag.
    RenderOptions ropt;
    std::vector<std::string> views, fields, steps, qs;
    std::exception_ptr settingsError;
    std::unique_ptr<OutputGuard> guard;
    try {
      parseSize(o->size, ropt.width, ropt.height);
      if (o->depth != -1 && o->depth < 1) throw InputError("--buffer-depth must be at least 1");
      ropt.regions = o->regions, ropt.earlyTermination = o->early, ropt.bufferDepth = o->depth > 0 ? o->depth : 0;
      ropt.buffers = o->buffers, ropt.pollInterval = o->poll, ropt.syncInterval = o->sync;
      ropt.threads = o->threads, ropt.bandRows = o->bandRows;
      try {
        ropt.interleave = parseInterleave(o->interleave);
        ropt.simd = parseSimdPath(o->simd);
        ropt.splitCells = o->splitCells;
        ropt.validate();
      } catch (const InputError& e) {
        throw InputError(flagMessage(e.what()));
      }
      if (o->distribution != "auto" && o->distribution != "round-robin" && o->distribution != "as-read")
        throw InputError("--distribution '" + o->distribution + "': expected auto, round-robin or as-read");
      if (o->orbit < 0) throw InputError("--orbit must not be negative");
      if (!o->colorIn.empty() && o->depthIn.empty()) throw InputError("--color-in needs --depth-in");
      if (!(o->depthOutOpacity > 0 && o->depthOutOpacity <= 1))
        throw InputError("--depth-out-opacity " + std::to_string(o->depthOutOpacity) + ": expected in (0, 1]");
      o->surfaces.parse();
      views = splitList(o->view);
      if (o->camera.empty()) {
        if (views.empty()) throw InputError("--view '" + o->view + "': no view given");
        for (auto& v : views)
          if (!isViewPreset(v)) throw InputError("unknown view '" + v + "' (expected +x, -x, +y, -y, +z, -z or iso)");
      }
      fields = splitList(o->field);
      if (fields.empty()) fields.push_back("");
      steps = seriesFiles(o->meshes);
      qs = splitList(o->q);
      if (!qs.empty()) {
        if (steps.size() != 1 && steps.size() != qs.size())
          throw InputError("--q: " + std::to_string(qs.size()) + " solution file(s) for " + std::to_string(steps.size()) +
                           " grid files (give one grid, or one per solution)");
        if (steps.size() == 1) steps.assign(qs.size(), steps[0]);
      }
      if (root) {
        // Every file the run reads (a .pvd's steps, a .pvtu's pieces) is safe
        // from every output, numbered frame names included (checked as each
        // frame is written, and the first frame's names here).
        std::vector<std::string> in = inputFilesOf(o->meshes);
        in.insert(in.end(), qs.begin(), qs.end());
        if (!o->tf.empty()) in.push_back(o->tf);
        if (!o->camera.empty()) in.push_back(o->camera);
        if (!o->depthIn.empty()) in.push_back(o->depthIn);
        if (!o->colorIn.empty()) in.push_back(o->colorIn);
        for (const auto& f : o->surfaces.inputFiles()) in.push_back(f);
        guard = std::make_unique<OutputGuard>(in);
        const double frames = double(steps.size()) * double(fields.size()) *
                              double(o->orbit > 0 ? size_t(o->orbit) : o->camera.empty() ? views.size() : 1);
        // Up to 10^5 frame names up front (a refusal before any frame is
        // written); past them, each frame's as it is written.
        const int n = frames > 1e9 ? 2 : int(frames);
        for (int f = 0; f < std::min(n, 100000); ++f) {
          guard->check("--out", frameName(o->out, f, n), f == 0);
          guard->check("--raw", frameName(o->raw, f, n), f == 0);
          guard->check("--depth-out", frameName(o->depthOut, f, n), f == 0);
        }
        guard->check("--stats", o->stats);
      }
    } catch (...) {
      settingsError = std::current_exception();
    }
    rootOrFail(world, [&] {
      if (settingsError) std::rethrow_exception(settingsError);
    });
    failAt("read", world);

    ReadOptions rd;
    rd.tetrahedralize = TetrahedralizeOptions{fields[0], o->mergePoints, o->cellToPoint};
    rd.keepGrids = fields.size() > 1 || o->surfaces.needsGrids();
    SeriesReader series(rd, world);
    MeshShare share = series.read(steps[0], qs.empty() ? std::string() : qs[0]);
    if (!o->surfaces.empty()) o->surfaces.build(share, rd.tetrahedralize, world);
    if (root) {
      if (share.report.fieldFromCells)
        std::cerr << "tetvr: note: cell array '" << share.report.field << "' rendered "
                  << (share.report.cellToPoint ? "averaged onto the points\n" : "constant per cell\n");
      if (share.report.fieldIsMagnitude)
        std::cerr << "tetvr: note: vector array '" << share.report.field << "' rendered as its magnitude\n";
    }
    ropt.distribution = o->distribution == "round-robin" ? Distribution::RoundRobin
                        : o->distribution == "as-read"   ? Distribution::AsGiven
                                                         : share.distribution;
    failAt("distribute", world);
    auto renderer = std::make_unique<Renderer>(share.part(), ropt, &world);
    const SetupStats setup = renderer->setupStats();
    if (root && !setup.threadNote.empty()) std::cerr << "tetvr: note: " << setup.threadNote << "\n";
    if (fields.size() <= 1) share = MeshShare{};  // the renderer holds what it needs
    const Bounds b = renderer->bounds();

    Camera base;
    TransferFunction userTf;
    // What every frame composites with its volume: rank 0 reads the layer,
    // the renderer shares it (tetvr/surfaces.hpp).
    FrameGeometry geometry;
    geometry.depthOutOpacity = o->depthOut.empty() ? 0.0 : o->depthOutOpacity;
    rootOrFail(world, [&] {
      if (!o->tf.empty()) userTf = loadTransferFunction(o->tf);
      if (!o->camera.empty()) base = loadCamera(o->camera);
      if (!o->depthIn.empty()) geometry.opaque = loadOpaqueLayer(o->depthIn, o->colorIn, ropt.width, ropt.height);
    });
    // Every rank needs the same TF and cameras: rank 0 parsed them; share as JSON.
    if (!o->tf.empty()) userTf = parseTransferFunction(world.broadcastString(root ? userTf.toJson().dump() : "", 0), "transfer function");
    auto tfFor = [&](double smin, double smax) {
      TransferFunction tf = o->tf.empty() ? defaultTransferFunction(smin, smax, b.diagonal()) : userTf;
      if (o->tfRescale) tf.rescale(smin, smax);
      if (tf.unitDistance <= 0) tf.unitDistance = b.diagonal() / 10.0;
      return tf;
    };
    std::vector<Camera> cams;
    if (!o->camera.empty()) {
      cams.push_back(parseCamera(world.broadcastString(root ? base.toJson().dump() : "", 0), "camera"));
    } else {
      for (auto& v : views) cams.push_back(presetCamera(v, b, o->parallel, double(ropt.width) / ropt.height));
    }
    for (auto& c : cams)
      if (o->zoom != 1.0) c.zoom(o->zoom);
    // An orbit's cameras are made as the frames come (not a billion up front).
    const size_t nCams = o->orbit > 0 ? size_t(o->orbit) : cams.size();
    auto cameraAt = [&, start = cams.front()](size_t c) {
      return o->orbit > 0 ? orbit(start, 2 * M_PI * double(c) / o->orbit) : cams[c];
    };
    const uint64_t frames64 = uint64_t(steps.size()) * fields.size() * nCams;
    if (frames64 > uint64_t(1e9)) throw SharedInputError(std::to_string(frames64) + " frames: more than 10^9 (--orbit, --view, --field, steps)");
    const int nFrames = int(frames64);
    // Without --stats no frame's details are kept (only the table's sums);
    // with it they stream to a temporary file (memory bounded either way).
    StatsRecorder rec(o->stats.empty() ? StatsRecorder::FrameLog::None : StatsRecorder::FrameLog::Spill);
    nlohmann::json stepJson = nlohmann::json::array();  // (kept for --stats only)
    double readSum = 0, setSum = 0;                      // over the steps after the first
    std::vector<TransferFunction> tfs(fields.size());
    const bool tty = root && isatty(2);
    int frame = 0;
    bool warnedBlank = false;
    for (size_t s = 0; s < steps.size(); ++s) {
      double tRead = 0, tSet = 0;
      if (s > 0) {  // a time step: new values for the same cells
        double t0 = world.wtime();
        share = series.read(steps[s], qs.empty() ? std::string() : qs[s]);  // the same mesh, the first step's field
        tRead = world.wtime() - t0;
        if (!o->surfaces.empty()) o->surfaces.build(share, rd.tetrahedralize, world);  // (an isosurface follows the step)
        t0 = world.wtime();
        renderer->setScalars(share.part());
        tSet = world.wtime() - t0;
        if (fields.size() <= 1) share = MeshShare{};
      }
      for (size_t fi = 0; fi < fields.size(); ++fi) {
        if (fi > 0) {  // another field of the same mesh
          double t0 = world.wtime();
          TetMesh values;
          allOrFail(world, [&] {
            values = share.field(TetrahedralizeOptions{fields[fi], o->mergePoints, o->cellToPoint});
          });
          values.field = world.broadcastString(values.field, 0);
          MeshPart part = viewAsPart(values);
          part.source = steps[s];
          renderer->setScalars(part);
          tSet += world.wtime() - t0;
        }
        // One TF per field, from the first step (frames comparable over time).
        if (s == 0) tfs[fi] = tfFor(renderer->scalarMin(), renderer->scalarMax());
        const TransferFunction& tf = tfs[fi];
        for (size_t c = 0; c < nCams; ++c, ++frame) {
          const Camera cam = cameraAt(c);
          FrameStats st;
          if (frame == 1) failAt("frame", world);
          Image img = renderer->render(
              cam, tf, o->surfaces.empty() ? geometry : o->surfaces.frame(cam, ropt.width, ropt.height, ropt.threads, geometry), &st);
          rec.addFrame(world, st, {{"camera", cam.toJson()}, {"step", s}, {"field", renderer->field()}});
          // A write that fails on rank 0 ends every rank (none waits for the next frame).
          rootOrFail(world, [&] {
            if (frame >= 100000) {
              guard->check("--out", frameName(o->out, frame, nFrames), false);
              guard->check("--raw", frameName(o->raw, frame, nFrames), false);
              guard->check("--depth-out", frameName(o->depthOut, frame, nFrames), false);
            }
            if (!o->out.empty()) {
              std::vector<unsigned char> rgb = compositeRgb8(img, tf.background);
              if (o->legend)
                drawLegend(rgb, img.width, img.height, tf, renderer->field(), renderer->scalarMin(), renderer->scalarMax());
              writePngRgb(frameName(o->out, frame, nFrames), img.width, img.height, rgb);
            }
            if (!o->raw.empty()) writeNpy(frameName(o->raw, frame, nFrames), img);
            if (!o->depthOut.empty())
              writeNpyFloats(frameName(o->depthOut, frame, nFrames), img.depth, {img.height, img.width});
          });
          if (root) {
            // A blank frame is almost never what was meant: say why it may be.
            bool blank = true;
            for (size_t i = 3; i < img.rgba.size() && blank; i += 4) blank = img.rgba[i] == 0.0f;
            if (blank && !warnedBlank) {
              warnedBlank = true;
              std::cerr << "tetvr: note: frame " << frame << " is empty: " <<
                  (renderer->scalarMin() == renderer->scalarMax()
                       ? "the field '" + renderer->field() + "' is constant (" + std::to_string(renderer->scalarMin()) +
                             "), so a transfer function over its range sees one value"
                       : "the transfer function's opacity may be zero over the field's range [" +
                             std::to_string(renderer->scalarMin()) + ", " + std::to_string(renderer->scalarMax()) +
                             "], or the view misses the mesh") << "\n";
            }
            if (tty)
              std::cerr << "\rtetvr: frame " << frame + 1 << "/" << nFrames << ", " << double(frame + 1) / rec.seconds()
                        << " frames/s   " << std::flush;
          }
        }
      }
      if (!o->stats.empty()) stepJson.push_back({{"file", steps[s]}, {"read_s", tRead}, {"set_scalars_s", tSet}});
      if (s > 0) readSum += tRead, setSum += tSet;
    }
    if (tty) std::cerr << "\n";
    rec.addRanks(world);
    if (!o->stats.empty()) rootOrFail(world, [&] {
      nlohmann::json info;
      info["mesh"] = steps[0];
      info["field"] = renderer->field();
      info["cells"] = setup.totalCells;
      info["input_cells"] = setup.inputCells;
      info["skipped_cells"] = {{"zero_volume", setup.zeroVolume}};
      info["inverted_cells"] = setup.inverted;
      info["settings"] = settingsJson(renderer->options(), world.size(), &setup);
      info["machine"] = {{"mpi", cli::mpiVersion()}};
      info["distribution"] = {{"bytes_received_rank0", setup.bytesReceived}, {"seconds", setup.seconds}};
      info["setup_s"] = setup.seconds;
      info["transfer_function"] = tfs[0].toJson();
      if (steps.size() > 1) info["steps"] = stepJson;
      rec.write(o->stats, info);
    });
    if (root) {
      if (o->table) std::cerr << rec.table();
      std::cerr << "tetvr: " << setup.totalCells << " cells on " << world.size() << " rank(s), " << nFrames
                << " frame(s), " << rec.seconds() / double(nFrames) << " s per frame\n";
      if (steps.size() > 1) {
        std::cerr << "tetvr: per time step beyond its frames: " << readSum / double(steps.size() - 1) << " s reading, "
                  << setSum / double(steps.size() - 1) << " s setting the scalars\n";
      }
    }
  });
}

}  // namespace tetvr::cli
