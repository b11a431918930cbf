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
                           {"native_segments_generated", &FrameStats::nativeSegments}};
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

std::string breakdownTable(const std::vector<std::vector<FrameStats>>& frames) {
  if (frames.empty() || frames[0].empty()) return "";
  const size_t P = frames[0].size();
  std::vector<std::array<double, 12>> perRank(P, std::array<double, 12>{});
  double wall = 0;
  for (auto& f : frames) {
    double fw = 0;
    for (size_t r = 0; r < P; ++r) {
      auto c = asArray(f[r].times);
      for (int i = 0; i < 11; ++i) perRank[r][size_t(i)] += c[size_t(i)];
      perRank[r][11] += f[r].seconds;
      fw = std::max(fw, f[r].seconds);
    }
    wall += fw;
  }
  std::string out;
  char line[200];
  std::snprintf(line, sizeof line, "%-10s %10s %10s %10s %9s\n", "component", "min s", "mean s", "max s", "max/mean");
  out += line;
  for (int i = 0; i < 12; ++i) {
    double lo = 1e300, hi = 0, sum = 0;
    for (size_t r = 0; r < P; ++r) {
      double v = perRank[r][size_t(i)];
      lo = std::min(lo, v), hi = std::max(hi, v), sum += v;
    }
    double mean = sum / double(P);
    std::snprintf(line, sizeof line, "%-10s %10.4f %10.4f %10.4f %9.2f\n", i < 11 ? componentName(Component(i)) : "frame",
                  lo, mean, hi, mean > 0 ? hi / mean : 1.0);
    out += line;
  }
  // The threads: each one's times and work (mean over the ranks, summed over
  // the frames), the imbalance and the cells set up by more than one thread.
  const size_t T = frames[0][0].threads.size();
  if (T > 1) {
    std::vector<std::array<double, 5>> th(T, std::array<double, 5>{});
    double imbSum = 0, imbMax = 0, setups = 0, again = 0;
    for (auto& f : frames)
      for (auto& r : f) {
        imbSum += r.threadImbalance / double(frames.size() * P);
        imbMax = std::max(imbMax, r.threadImbalance);
        setups += double(r.setups), again += double(r.duplicatedSetups);
        for (size_t t = 0; t < T && t < r.threads.size(); ++t) {
          const ThreadStats& q = r.threads[t];
          const double v[5] = {q.scan, q.merge, q.busy, double(q.setups), double(q.segments)};
          for (int k = 0; k < 5; ++k) th[t][size_t(k)] += v[k] / double(P);
        }
      }
    std::snprintf(line, sizeof line, "%-10s %10s %10s %10s %12s %12s\n", "thread", "t_scvt s", "t_merge s", "busy s",
                  "cells set up", "segments");
    out += line;
    for (size_t t = 0; t < T; ++t) {
      std::snprintf(line, sizeof line, "%-10zu %10.4f %10.4f %10.4f %12.0f %12.0f\n", t, th[t][0], th[t][1], th[t][2],
                    th[t][3], th[t][4]);
      out += line;
    }
    std::snprintf(line, sizeof line,
                  "%zu threads per rank: imbalance (max/mean busy) %.3f mean, %.3f worst; cells set up again by another "
                  "thread: %.0f (%.2f%% of set-ups)\n",
                  T, imbSum, imbMax, again, setups > 0 ? 100 * again / setups : 0.0);
    out += line;
  }
  std::snprintf(line, sizeof line, "%zu frame(s) on %zu rank(s): %.4f s per frame, %.2f frames/s\n", frames.size(), P,
                wall / double(frames.size()), wall > 0 ? double(frames.size()) / wall : 0.0);
  out += line;
  return out;
}

}  // namespace tetvr::stats
