// tetvr simulate MESH --ranks 128,1024,16384: the scale model (no MPI).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "tetvr/scale_model.hpp"

namespace tetvr::cli {

void addSimulate(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "Predict what each of P ranks would do for a frame (no MPI)");
  struct Opts {
    std::string mesh, field, ranks = "128,1024,16384", interleave = "scanline,pixel", view = "iso", size = "400x400", json;
    int depth = 0;
    bool mergePoints = false, parallel = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("mesh", o->mesh, "Mesh file")->required();
  cmd->add_option("--field", o->field, "Field (as for render)");
  cmd->add_flag("--merge-points", o->mergePoints, "Merge coincident points");
  cmd->add_option("--ranks", o->ranks, "Rank counts, comma-separated")->capture_default_str();
  cmd->add_option("--interleave", o->interleave, "scanline, pixel, or both")->capture_default_str();
  cmd->add_option("--view", o->view, "View preset")->capture_default_str();
  cmd->add_flag("--parallel", o->parallel, "Orthographic projection");
  cmd->add_option("--size", o->size, "Image size WxH")->capture_default_str();
  cmd->add_option("--buffer-depth", o->depth, "Segments per buffer (default: the renderer's, 4000 / P in [64, 4000])");
  cmd->add_option("--json", o->json, "Write every rank's predicted counts as JSON");
  cmd->callback([o] {
    int W, H;
    parseSize(o->size, W, H);
    std::vector<int> Ps;
    std::vector<Interleave> modes;
    {
      std::stringstream ss(o->ranks);
      std::string t;
      while (std::getline(ss, t, ',')) {
        int p = 0;
        try {
          p = std::stoi(t);
        } catch (...) {
        }
        if (p < 1 || p > (1 << 24)) throw InputError("--ranks: '" + t + "' is not a rank count");
        Ps.push_back(p);
      }
      std::stringstream si(o->interleave);
      while (std::getline(si, t, ',')) modes.push_back(parseInterleave(t));
    }
    if (o->depth < 0) throw InputError("--buffer-depth must be at least 1");
    TetMesh mesh = loadTetMesh(o->mesh, {o->field, o->mergePoints});
    Bounds b = mesh.bounds();
    TransferFunction tf = defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal());
    Camera cam = presetCamera(o->view, b, o->parallel, double(W) / H);
    ScaleModel model(mesh, cam, tf, W, H);
    std::printf("%s: %zu cells, view %s, %dx%d: %llu segments per frame\n", o->mesh.c_str(), mesh.cells.size(),
                o->view.c_str(), W, H, (unsigned long long)model.totalSegments());
    std::printf("%8s %-9s %6s %12s %12s %14s %14s %12s\n", "ranks", "interleave", "depth", "scan imbal.",
                "merge imbal.", "MB sent/rank", "max MB sent", "msgs/rank");
    nlohmann::json out = nlohmann::json::array();
    for (int P : Ps)
      for (auto mode : modes) {
        auto r = model.predict(P, mode, o->depth);
        std::printf("%8d %-9s %6d %12.3f %12.3f %14.3f %14.3f %12.1f\n", P, interleaveName(mode), r.depth,
                    r.scanImbalance, r.mergeImbalance, r.meanBytesSent / 1e6, r.maxBytesSent / 1e6, r.meanMessages);
        if (!o->json.empty()) {
          nlohmann::json ranks = nlohmann::json::array();
          for (auto& q : r.perRank)
            ranks.push_back({{"cells", q.cells}, {"segments_generated", q.segments}, {"segments_merged_in", q.mergedIn},
                             {"segments_sent", q.sent}, {"messages_sent", q.messages}, {"bytes_sent", q.bytesSent}});
          out.push_back({{"ranks", P}, {"interleave", interleaveName(mode)}, {"buffer_depth", r.depth},
                         {"scan_imbalance", r.scanImbalance}, {"merge_imbalance", r.mergeImbalance},
                         {"per_rank", ranks}});
        }
      }
    if (!o->json.empty()) std::ofstream(o->json) << out.dump(1) << "\n";
  });
}

}  // namespace tetvr::cli
