#include "stats/frame_report.hpp"

#include <algorithm>
#include <cstdio>

#include "stats/timeline.hpp"
#include "tetvr/stats.hpp"

namespace tetvr::stats {
namespace {
// The counters in a fixed order (their JSON names).
struct Field {
  const char* name;
  uint64_t FrameStats::*member;
};
const Field kCounters[] = {{"cells_projected", &FrameStats::cells},     {"cells_culled", &FrameStats::culledCells},
                           {"cells_clipped", &FrameStats::clippedCells}, {"regions_culled", &FrameStats::culledRegions},
                           {"segments_generated", &FrameStats::segments}, {"segments_sent", &FrameStats::segmentsSent},
                           {"segments_received", &FrameStats::segmentsReceived},
                           {"segments_merged_in", &FrameStats::received}, {"merges", &FrameStats::merges},
                           {"segments_dropped", &FrameStats::dropped},    {"runs_composited", &FrameStats::composited},
                           {"messages_sent", &FrameStats::messagesSent},  {"bytes_sent", &FrameStats::bytesSent},
                           {"blocked_sends", &FrameStats::blockedSends},  {"peak_unmerged_runs", &FrameStats::peakRuns},
                           {"peak_memory_bytes", &FrameStats::peakMemoryBytes},
                           {"native_cells_projected", &FrameStats::nativeCells},
                           {"native_segments_generated", &FrameStats::nativeSegments},
                           {"segments_behind_surface", &FrameStats::culledBehindSurface},
                           {"cells_behind_surface", &FrameStats::cellsBehindSurface},
                           {"surface_fragments", &FrameStats::fragments}};
constexpr int kNumCounters = int(sizeof(kCounters) / sizeof(kCounters[0]));
static_assert(kNumCounters + 11 + 1 <= kPackedFrameStats, "packing space");
}  // namespace

// In the order of Component.
constexpr double FrameTimes::* kTimes[kComponents] = {
    &FrameTimes::init, &FrameTimes::scvt, &FrameTimes::merge,    &FrameTimes::misc,     &FrameTimes::copy,    &FrameTimes::poll,
    &FrameTimes::send, &FrameTimes::recv, &FrameTimes::sendWait, &FrameTimes::recvWait, &FrameTimes::syncWait};

std::array<double, kComponents> asArray(const FrameTimes& t) {
  std::array<double, kComponents> a{};
  for (int i = 0; i < kComponents; ++i) a[size_t(i)] = t.*kTimes[i];
  return a;
}
void toFrameTimes(const std::array<double, kComponents>& a, FrameTimes& t) {
  for (int i = 0; i < kComponents; ++i) t.*kTimes[i] = a[size_t(i)];
}

size_t packedFrameStatsSize(size_t threads) { return kPackedFrameStats + 3 + kPackedPerThread * threads; }

void packFrameStats(const FrameStats& s, double* out) {
  auto c = asArray(s.times);
  for (int i = 0; i < 11; ++i) out[i] = c[size_t(i)];
  out[11] = s.seconds;
  for (int i = 0; i < kNumCounters; ++i) out[12 + i] = double(s.*kCounters[i].member);
  double* t = out + kPackedFrameStats;
  t[0] = double(s.setups), t[1] = double(s.duplicatedSetups), t[2] = s.threadImbalance;
  t += 3;
  for (const ThreadStats& ts : s.threads) {
    t[0] = ts.scan, t[1] = ts.merge, t[2] = ts.busy, t[3] = double(ts.setups), t[4] = double(ts.segments);
    t += kPackedPerThread;
  }
}

FrameStats unpackFrameStats(const double* in, size_t threads) {
  FrameStats s;
  std::array<double, kComponents> c{};
  for (int i = 0; i < 11; ++i) c[size_t(i)] = in[i];
  toFrameTimes(c, s.times);
  s.seconds = in[11];
  for (int i = 0; i < kNumCounters; ++i) s.*kCounters[i].member = uint64_t(in[12 + i]);
  const double* t = in + kPackedFrameStats;
  s.setups = uint64_t(t[0]), s.duplicatedSetups = uint64_t(t[1]), s.threadImbalance = t[2];
  t += 3;
  for (size_t k = 0; k < threads; ++k, t += kPackedPerThread)
    s.threads.push_back({t[0], t[1], t[2], uint64_t(t[3]), uint64_t(t[4])});
  return s;
}

}  // namespace tetvr::stats

namespace tetvr {
nlohmann::json frameStatsJson(const FrameStats& s, int rank) {
  nlohmann::json comp, cnt;
  double sum = 0;
  auto c = stats::asArray(s.times);
  for (int i = 0; i < 11; ++i) {
    comp[stats::componentName(stats::Component(i))] = c[size_t(i)];
    sum += c[size_t(i)];
  }
  for (int i = 0; i < stats::kNumCounters; ++i) cnt[stats::kCounters[i].name] = s.*stats::kCounters[i].member;
  cnt["peak_unmerged_share"] = s.received ? double(s.peakRuns) / double(s.received) : 0.0;
  cnt["cells_set_up"] = s.setups;
  cnt["cells_set_up_again"] = s.duplicatedSetups;
  nlohmann::json threads = nlohmann::json::array();
  for (size_t t = 0; t < s.threads.size(); ++t) {
    const ThreadStats& ts = s.threads[t];
    threads.push_back({{"thread", t}, {"t_scvt", ts.scan}, {"t_merge", ts.merge}, {"busy_s", ts.busy},
                       {"cells_set_up", ts.setups}, {"segments_generated", ts.segments}});
  }
  return {{"rank", rank},          {"wall_s", s.seconds},         {"components_sum_s", sum}, {"components", comp},
          {"counters", cnt},       {"threads", threads},          {"thread_imbalance", s.threadImbalance}};
}

}  // namespace tetvr

namespace tetvr::stats {

void Breakdown::add(const std::vector<FrameStats>& f) {
  if (f.empty()) return;
  if (frames == 0) {
    ranks = f.size();
    threads = f[0].threads.size();
    perRank.assign(ranks, std::array<double, 12>{});
    perThread.assign(threads, std::array<double, 5>{});
  }
  ++frames;
  const size_t P = std::min(ranks, f.size());
  double fw = 0;
  for (size_t r = 0; r < P; ++r) {
    auto c = asArray(f[r].times);
    for (int i = 0; i < 11; ++i) perRank[r][size_t(i)] += c[size_t(i)];
    perRank[r][11] += f[r].seconds;
    fw = std::max(fw, f[r].seconds);
    imbalanceSum += f[r].threadImbalance / double(P);
    imbalanceMax = std::max(imbalanceMax, f[r].threadImbalance);
    setups += double(f[r].setups), setupsAgain += double(f[r].duplicatedSetups);
    for (size_t t = 0; t < threads && t < f[r].threads.size(); ++t) {
      const ThreadStats& q = f[r].threads[t];
      const double v[5] = {q.scan, q.merge, q.busy, double(q.setups), double(q.segments)};
      for (int k = 0; k < 5; ++k) perThread[t][size_t(k)] += v[k] / double(P);
    }
  }
  wall += fw;
}

std::string breakdownTable(const Breakdown& b) {
  if (b.frames == 0 || b.ranks == 0) return "";
  const size_t P = b.ranks;
  std::string out;
  char line[200];
  std::snprintf(line, sizeof line, "%-10s %10s %10s %10s %9s\n", "component", "min s", "mean s", "max s", "max/mean");
  out += line;
  for (int i = 0; i < 12; ++i) {
    double lo = 1e300, hi = 0, sum = 0;
    for (size_t r = 0; r < P; ++r) {
      double v = b.perRank[r][size_t(i)];
      lo = std::min(lo, v), hi = std::max(hi, v), sum += v;
    }
    double mean = sum / double(P);
    std::snprintf(line, sizeof line, "%-10s %10.4f %10.4f %10.4f %9.2f\n", i < 11 ? componentName(Component(i)) : "frame",
                  lo, mean, hi, mean > 0 ? hi / mean : 1.0);
    out += line;
  }
  // The threads: each one's times and work (mean over the ranks, summed over
  // the frames), the imbalance and the cells set up by more than one thread.
  const size_t T = b.threads;
  if (T > 1) {
    std::snprintf(line, sizeof line, "%-10s %10s %10s %10s %12s %12s\n", "thread", "t_scvt s", "t_merge s", "busy s",
                  "cells set up", "segments");
    out += line;
    for (size_t t = 0; t < T; ++t) {
      const auto& th = b.perThread[t];
      std::snprintf(line, sizeof line, "%-10zu %10.4f %10.4f %10.4f %12.0f %12.0f\n", t, th[0], th[1], th[2], th[3], th[4]);
      out += line;
    }
    std::snprintf(line, sizeof line,
                  "%zu threads per rank: imbalance (max/mean busy) %.3f mean, %.3f worst; cells set up again by another "
                  "thread: %.0f (%.2f%% of set-ups)\n",
                  T, b.imbalanceSum / double(b.frames), b.imbalanceMax, b.setupsAgain,
                  b.setups > 0 ? 100 * b.setupsAgain / b.setups : 0.0);
    out += line;
  }
  std::snprintf(line, sizeof line, "%zu frame(s) on %zu rank(s): %.4f s per frame, %.2f frames/s\n", b.frames, P,
                b.wall / double(b.frames), b.wall > 0 ? double(b.frames) / b.wall : 0.0);
  out += line;
  return out;
}

}  // namespace tetvr::stats
