// Per-rank frame statistics on the wire: a flat array of doubles to gather.
#pragma once
#include "tetvr/renderer.hpp"

namespace tetvr::stats {

constexpr int kPackedFrameStats = 11 + 18;
void packFrameStats(const FrameStats& s, double* out);
FrameStats unpackFrameStats(const double* in);
std::string breakdownTable(const std::vector<std::vector<FrameStats>>& frames);

}  // namespace tetvr::stats
