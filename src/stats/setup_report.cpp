// The stats file's set-up parts and the memory of each stage of a run
// (docs/stats.md): what a big mesh costs where, per rank and per cell.
#include <algorithm>

#include "tetvr/stats.hpp"

namespace tetvr {

nlohmann::json setupPartsJson(const SetupStats& s) {
  return {{"check_s", s.checkSeconds},     {"exchange_s", s.exchangeSeconds}, {"order_s", s.orderSeconds},
          {"split_s", s.splitSeconds},     {"kd_tree_s", s.kdTreeSeconds},    {"threads_s", s.threadsSeconds},
          {"threads", s.threads},          {"took_mesh", s.tookMesh}};
}

nlohmann::json memoryStagesJson(Transport& t, const std::array<double, 3>& peaks, double readCells, double cells) {
  const double mine[5] = {peaks[0], peaks[1], peaks[2], readCells, cells};
  const std::vector<double> all = t.gather(mine, 0);
  if (t.rank() != 0) return {};
  static const char* kStage[3] = {"read", "setup", "frame"};
  nlohmann::json j;
  const size_t P = all.size() / 5;
  for (int k = 0; k < 3; ++k) {
    nlohmann::json bytes = nlohmann::json::array(), perCell = nlohmann::json::array();
    double peak = 0, worst = 0;
    for (size_t r = 0; r < P; ++r) {
      const double b = all[5 * r + size_t(k)];
      // Per cell of what the rank holds at that stage: read, the cells it
      // read; set-up and frame, the cells it draws.
      const double n = k == 0 ? all[5 * r + 3] : all[5 * r + 4];
      bytes.push_back(uint64_t(b));
      perCell.push_back(n > 0 ? b / n : 0.0);
      peak = std::max(peak, b);
      worst = std::max(worst, n > 0 ? b / n : 0.0);
    }
    j[std::string(kStage[k]) + "_peak_bytes_by_rank"] = bytes;
    j[std::string(kStage[k]) + "_bytes_per_cell_by_rank"] = perCell;
    j[std::string(kStage[k]) + "_peak_bytes_max"] = uint64_t(peak);
  }
  double total = 0, run = 0;
  for (size_t r = 0; r < P; ++r) total += all[5 * r + 4];
  for (size_t r = 0; r < P; ++r) run = std::max({run, all[5 * r], all[5 * r + 1], all[5 * r + 2]});
  j["cells"] = uint64_t(total);
  // One process: the run's peak over all its cells (the figure of issue 23's "bytes per tetrahedron").
  j["peak_bytes_per_cell"] = P == 1 && total > 0 ? run / total : 0.0;
  return j;
}

}  // namespace tetvr
