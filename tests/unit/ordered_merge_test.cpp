// The ordered merge of own and arrived segments: every segment reaches the
// store exactly once, whatever the queues hold or overflow, and with both
// sides keeping up they reach it in visiting order (one run per ray).
#include "render/ordered_merge.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

using tetvr::RaySegment;
using tetvr::render::OrderedMerge;
using tetvr::render::SegmentStore;

namespace {
// A ray through `n` cells: segment k spans [1 + k/8, 1 + (k+1)/8] (exact in
// float), comes from cell k (visiting order k) and has its own colour.
std::vector<RaySegment> chain(uint32_t pixel, int n, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.01f, 0.2f);
  std::vector<RaySegment> s;
  for (int k = 0; k < n; ++k) {
    float a = u(rng);
    s.push_back({pixel, 1 + k / 8.0f, 1 + (k + 1) / 8.0f, 0.5f * a, 0.3f * a, 0.1f * a, a, uint32_t(k)});
  }
  return s;
}
void composite(const std::vector<RaySegment>& s, double out[4]) {  // in order, in double
  double R[4] = {0, 0, 0, 0};
  for (auto& g : s) {
    double t = 1 - R[3];
    const float c[4] = {g.r, g.g, g.b, g.a};
    for (int k = 0; k < 4; ++k) R[k] += t * c[k];
  }
  std::copy(R, R + 4, out);
}
}  // namespace

TEST(OrderedMerge, EverySegmentGoesInOnceThroughOverflowingQueues) {
  std::mt19937 rng(7);
  const int pixels = 40, cells = 50;
  std::vector<std::vector<RaySegment>> rays;
  std::vector<RaySegment> own, other;  // this rank: even cells; another rank: odd ones
  for (int p = 0; p < pixels; ++p) {
    rays.push_back(chain(uint32_t(p), cells, rng));
    for (auto& s : rays.back()) (s.order % 2 ? other : own).push_back(s);
  }
  // Both streams in visiting order (as ranks produce them), pixels interleaved.
  auto byOrder = [](const RaySegment& a, const RaySegment& b) { return a.order < b.order; };
  std::stable_sort(own.begin(), own.end(), byOrder);
  std::stable_sort(other.begin(), other.end(), byOrder);
  for (size_t keep : {size_t(0), size_t(5), size_t(30), size_t(1000)}) {
    SegmentStore store(pixels, 2.0f);
    OrderedMerge merge(store, 64);  // far fewer than the 2000 segments: the rings overflow
    size_t i = 0, j = 0;
    std::uniform_int_distribution<int> burst(0, 90);
    while (i < own.size() || j < other.size()) {
      for (int b = burst(rng); b > 0 && i < own.size(); --b) merge.own(own[i++]);
      for (int b = burst(rng); b > 0 && j < other.size(); --b) merge.arrived(other[j].pixel, other[j]), ++j;
      merge.release(i < own.size() ? own[i].order : UINT32_MAX, keep);
    }
    merge.releaseAll();
    EXPECT_EQ(merge.waiting(), 0u);
    EXPECT_EQ(store.counters().received, size_t(pixels * cells)) << "keep " << keep;
    for (int p = 0; p < pixels; ++p) {
      EXPECT_EQ(store.runCount(uint32_t(p)), 1u) << "pixel " << p << " keep " << keep;
      double want[4];
      composite(rays[size_t(p)], want);
      float got[4];
      store.composite(uint32_t(p), got);
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(got[k], want[k], 2e-6) << "pixel " << p << " keep " << keep;
    }
  }
}

TEST(OrderedMerge, OwnSegmentsWaitForTheArrivedOnesBetweenThem) {
  // One ray, cells alternating between this rank (even) and another (odd);
  // the other rank's segments arrive in bursts, late. Merged in visiting
  // order, the ray never holds more than one run.
  std::mt19937 rng(3);
  auto ray = chain(0, 200, rng);
  SegmentStore store(1, 2.0f);
  OrderedMerge merge(store, 1024);
  uint32_t k = 0;  // cells scan-converted so far
  std::vector<RaySegment> late;
  while (k < ray.size()) {
    for (const uint32_t end = std::min<uint32_t>(k + 7, uint32_t(ray.size())); k < end; ++k) {
      if (k % 2 == 0) merge.own(ray[k]);
      else late.push_back(ray[k]);
    }
    if (late.size() > 9) {  // a burst of the other rank's segments arrives
      for (auto& s : late) merge.arrived(0, s);
      late.clear();
    }
    merge.release(k, 1024);
    EXPECT_LE(store.runCount(0), 1u) << "after cell " << k;
  }
  for (auto& s : late) merge.arrived(0, s);
  merge.releaseAll();
  EXPECT_EQ(store.counters().peakRuns, 1u);
  EXPECT_EQ(store.counters().received, ray.size());
  EXPECT_EQ(store.runCount(0), 1u);
}
