// Per-rank frame statistics on the wire: a flat array of doubles to gather.
#pragma once
#include "tetvr/renderer.hpp"
#include "tetvr/stats.hpp"

namespace tetvr::stats {

// The fixed part, then the threads: set-ups, duplicated set-ups, imbalance,
// and per thread scan, merge and busy seconds, set-ups and segments (every
// rank has the same number of threads, so every rank packs as many values).
constexpr int kPackedFrameStats = 11 + 24;
constexpr int kPackedPerThread = 5;
size_t packedFrameStatsSize(size_t threads);
void packFrameStats(const FrameStats& s, double* out);
FrameStats unpackFrameStats(const double* in, size_t threads);
std::string breakdownTable(const Breakdown& b);

}  // namespace tetvr::stats
