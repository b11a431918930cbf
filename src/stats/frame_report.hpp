// Per-rank frame statistics on the wire (a flat array of doubles to gather),
// as JSON (the stats file schema, docs/stats.md), and the end-of-run table.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tetvr/renderer.hpp"

namespace tetvr::stats {

constexpr int kPackedFrameStats = 11 + 18;
void packFrameStats(const FrameStats& s, double* out);
FrameStats unpackFrameStats(const double* in);
nlohmann::json frameStatsJson(const FrameStats& s, int rank);
// frames[f][r]: per component min / mean / max over ranks (summed over
// frames), load imbalance (max / mean), frames per second.
std::string breakdownTable(const std::vector<std::vector<FrameStats>>& frames);

}  // namespace tetvr::stats
