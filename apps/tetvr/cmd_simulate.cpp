// tetvr simulate MESH --ranks 128,1024,16384: the scale model (no MPI).
#include <cmath>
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
    std::string threads = "1";
    int depth = 0, bandRows = 0;
    double cells = 0;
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
  cmd->add_option("--threads", o->threads, "Threads per rank, comma-separated (each thread draws bands of rows)")
      ->capture_default_str();
  cmd->add_option("--band-rows", o->bandRows, "Rows per thread band (default: the renderer's)");
  cmd->add_option("--cells", o->cells,
                  "Extrapolate to this many cells (the mesh refined: each rank's cells and nodes scaled, its segments "
                  "by the cube root); default: the mesh as it is");
  cmd->add_option("--json", o->json, "Write every rank's predicted counts as JSON");
  cmd->callback([o] {
    int W, H;
    parseSize(o->size, W, H);
    std::vector<Interleave> modes;
    auto counts = [](const std::string& list, const char* flag, int most) {
      std::vector<int> out;
      for (const std::string& t : splitList(list)) {
        int p = 0;
        size_t used = 0;
        try {
          p = std::stoi(t, &used);
        } catch (...) {
        }
        if (used != t.size() || p < 1 || p > most) throw InputError(std::string(flag) + ": '" + t + "' is not a count in [1, " + std::to_string(most) + "]");
        out.push_back(p);
      }
      if (out.empty()) throw InputError(std::string(flag) + ": no count given");
      return out;
    };
    const std::vector<int> Ps = counts(o->ranks, "--ranks", 1 << 24), Ts = counts(o->threads, "--threads", 1024);
    for (const std::string& t : splitList(o->interleave)) modes.push_back(parseInterleave(t));
    if (o->depth < 0) throw InputError("--buffer-depth must be at least 1");
    if (o->bandRows < 0) throw InputError("--band-rows must be at least 1");
    if (o->cells < 0 || !std::isfinite(o->cells) || o->cells > 1e15)
      throw InputError("--cells must be a cell count in [1, 1e15]");
    TetMesh mesh = loadTetMesh(o->mesh, {o->field, o->mergePoints});
    Bounds b = mesh.bounds();
    TransferFunction tf = defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal());
    Camera cam = presetCamera(o->view, b, o->parallel, double(W) / H);
    ScaleModel model(mesh, cam, tf, W, H);
    std::printf("%s: %zu cells, view %s, %dx%d: %llu segments per frame\n", o->mesh.c_str(), mesh.cells.size(),
                o->view.c_str(), W, H, (unsigned long long)model.totalSegments());
    if (model.nativeCells())
      std::printf("  of which hexahedra, voxels, wedges and pyramids: %llu cells, %llu segments\n",
                  (unsigned long long)model.nativeCells(), (unsigned long long)model.nativeSegments());
    const double refine = o->cells > 0 ? o->cells / double(std::max<size_t>(1, mesh.cells.size())) : 1.0;
    if (o->cells > 0) {
      std::printf("extrapolated to %.4g cells (%.4g times the mesh; segments %.3g times)\n", o->cells, refine,
                  std::cbrt(std::max(1.0, refine)));
      if (refine < 1) std::printf("  (--cells is below the mesh's: the mesh as it is)\n");
    }
    const MemoryModel memory;
    static const char* kStage[3] = {"read", "set-up", "frame"};
    std::printf("%8s %7s %-9s %6s %12s %12s %14s %14s %12s %9s %12s %11s %12s %12s %12s %7s\n", "ranks", "threads",
                "interleave", "depth", "scan imbal.", "merge imbal.", "MB sent/rank", "max MB sent", "msgs/rank",
                "band rows", "thread imbal.", "set-ups +%", "cells/rank", "segs/rank", "peak MB/rank", "at");
    nlohmann::json out = nlohmann::json::array();
    for (int P : Ps)
      for (int T : Ts)
        for (auto mode : modes) {
          auto r = model.predict(P, mode, o->depth, T, o->bandRows);
          if (size_t(P) > mesh.cells.size() && refine > 1)
            std::fprintf(stderr, "tetvr: note: %d ranks, %zu cells measured: ranks without a cell stay empty when "
                         "extrapolated (measure a bigger mesh)\n", P, mesh.cells.size());
          ScaleModel::countNodes(mesh, r);
          model.predictMemory(r, memory, refine);
          // The busiest rank: its load and its peak (memory follows the cells).
          const ModelRank* top = &r.perRank[0];
          for (const ModelRank& q : r.perRank)
            if (q.peakBytes > top->peakBytes) top = &q;
          const double distinct = double(r.setups - r.duplicatedSetups);
          std::printf("%8d %7d %-9s %6d %12.3f %12.3f %14.3f %14.3f %12.1f %9d %12.3f %11.2f %12llu %12llu %12.1f %7s\n",
                      P, T, interleaveName(mode), r.depth, r.scanImbalance, r.mergeImbalance, r.meanBytesSent / 1e6,
                      r.maxBytesSent / 1e6, r.meanMessages, r.bandRows, r.threadImbalance,
                      distinct > 0 ? 100.0 * double(r.duplicatedSetups) / distinct : 0.0,
                      (unsigned long long)top->cells, (unsigned long long)top->segments, double(top->peakBytes) / 1e6,
                      kStage[top->peakStage]);
          if (!o->json.empty()) {
            nlohmann::json ranks = nlohmann::json::array();
            for (size_t k = 0; k < r.perRank.size(); ++k) {
              const auto& q = r.perRank[k];
              nlohmann::json th = nlohmann::json::array();
              for (int t = 0; t < T; ++t) {
                const auto& p = r.perThread[k * size_t(T) + size_t(t)];
                th.push_back({{"cells_set_up", p.setups}, {"segments_generated", p.segments}});
              }
              ranks.push_back({{"cells", q.cells}, {"nodes", q.nodes}, {"segments_generated", q.segments},
                               {"segments_merged_in", q.mergedIn}, {"segments_sent", q.sent},
                               {"messages_sent", q.messages}, {"bytes_sent", q.bytesSent},
                               {"predicted_peak_bytes", q.peakBytes}, {"peak_stage", kStage[q.peakStage]},
                               {"threads", th}});
            }
            out.push_back({{"ranks", P}, {"threads", T}, {"cells_extrapolated_to", o->cells > 0 ? o->cells : double(mesh.cells.size())}, {"band_rows", r.bandRows}, {"interleave", interleaveName(mode)},
                           {"buffer_depth", r.depth}, {"scan_imbalance", r.scanImbalance},
                           {"merge_imbalance", r.mergeImbalance}, {"thread_imbalance", r.threadImbalance},
                           {"cells_set_up", r.setups}, {"cells_set_up_again", r.duplicatedSetups}, {"per_rank", ranks}});
          }
        }
    if (!o->json.empty()) std::ofstream(o->json) << out.dump(1) << "\n";
  });
}

}  // namespace tetvr::cli
