// The ordered merge of own and arrived segments: every segment reaches the
// store exactly once and in the frame's visiting order, whatever the bursts
// in which the streams arrive, so the store ends bit for bit as one process
// (every segment inserted in visiting order) leaves it.
#include "render/ordered_merge.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

using tetvr::RaySegment;
using tetvr::render::OrderedMerge;
using tetvr::render::SegmentStore;

namespace {
// Rays through `cells` cells: cell k spans depths [1 + k/8, 1 + (k+1)/8]
// (exact in float) on every pixel it covers (about half of them), with its
// own colour; cell k lies on rank k mod ranks (round robin).
struct Scene {
  int pixels, cells, ranks;
  std::vector<std::vector<RaySegment>> byRank;  // each rank's segments, in visiting order
  std::vector<RaySegment> serial;               // all of them in visiting order
};
Scene makeScene(int pixels, int cells, int ranks, unsigned seed) {
  Scene s{pixels, cells, ranks, std::vector<std::vector<RaySegment>>(size_t(ranks)), {}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.01f, 0.4f);
  for (int k = 0; k < cells; ++k)
    for (int p = 0; p < pixels; ++p) {
      if (rng() % 2) continue;
      const float a = u(rng);
      RaySegment g{uint32_t(p), 1 + k / 8.0f, 1 + (k + 1) / 8.0f, 0.5f * a, 0.3f * a, 0.1f * a, a, uint32_t(3 * k)};
      s.serial.push_back(g);
      s.byRank[size_t(k % ranks)].push_back(g);
    }
  return s;
}
void expectSameStore(SegmentStore& got, SegmentStore& want, int pixels, const char* what) {
  for (int p = 0; p < pixels; ++p) {
    float a[4], b[4];
    got.composite(uint32_t(p), a);
    want.composite(uint32_t(p), b);
    EXPECT_EQ(std::memcmp(a, b, sizeof a), 0) << what << ": pixel " << p << " differs from the serial merge";
  }
}
}  // namespace

// Rank `self` of `ranks`: its own segments come as it scans, the others' in
// random bursts, each burst with its frontier (as the exchange's trailer).
void mergeInBursts(int ranks, int self, unsigned seed, double opaque) {
  const Scene sc = makeScene(24, 120, ranks, seed);
  SegmentStore serial(size_t(sc.pixels), float(opaque));
  for (const auto& g : sc.serial) serial.insert(g.pixel, g);

  SegmentStore store(size_t(sc.pixels), float(opaque));
  OrderedMerge merge(store, ranks, self, 16);  // small rings: they must grow, never merge out of order
  std::mt19937 rng(seed + 1);
  std::vector<size_t> next(size_t(ranks), 0);
  std::vector<uint32_t> frontier(size_t(ranks), 0);
  auto left = [&](int r) { return sc.byRank[size_t(r)].size() - next[size_t(r)]; };
  bool more = true;
  while (more) {
    more = false;
    for (int r = 0; r < ranks; ++r) {
      const auto& mine = sc.byRank[size_t(r)];
      size_t n = std::min<size_t>(left(r), rng() % 40);
      for (size_t i = 0; i < n; ++i, ++next[size_t(r)]) {
        const RaySegment& g = mine[next[size_t(r)]];
        if (r == self) merge.own({g.pixel, g.zin, g.zout, g.r, g.g, g.b, g.a, g.order});
        else merge.arrived(r, g.pixel, g);
      }
      if (left(r) > 0) {
        more = true;
        // The frontier: the next segment's order, or sometimes only the last
        // one's (a sender knows no more), never less than before.
        const uint32_t f = rng() % 3 || next[size_t(r)] == 0 ? mine[next[size_t(r)]].order : mine[next[size_t(r)] - 1].order;
        frontier[size_t(r)] = std::max(frontier[size_t(r)], f);
        merge.advance(r, frontier[size_t(r)]);
      } else {
        merge.advance(r, UINT32_MAX);
      }
      merge.release();
    }
  }
  merge.releaseAll();
  EXPECT_EQ(merge.waiting(), 0u);
  EXPECT_EQ(store.counters().received, sc.serial.size());
  EXPECT_EQ(store.counters().merges, serial.counters().merges);
  EXPECT_EQ(store.counters().peakRuns, serial.counters().peakRuns) << "merged in order, a ray holds what one process holds";
  expectSameStore(store, serial, sc.pixels, "bursts");
}

TEST(OrderedMerge, TwoRanksInBurstsMergeAsOneProcess) { mergeInBursts(2, 0, 5, 2.0); }
TEST(OrderedMerge, FiveRanksInBurstsMergeAsOneProcess) { mergeInBursts(5, 3, 9, 2.0); }
TEST(OrderedMerge, EarlyTerminationCutsAsOneProcess) { mergeInBursts(3, 1, 11, 0.9); }

TEST(OrderedMerge, NothingMergesPastAStreamsFrontier) {
  // Rank 1's frontier says it may still send order 5: own segments after it wait.
  SegmentStore store(1, 2.0f);
  OrderedMerge merge(store, 2, 0, 64);
  merge.own({0, 1, 2, 0.1f, 0.1f, 0.1f, 0.1f, 2});
  merge.own({0, 3, 4, 0.1f, 0.1f, 0.1f, 0.1f, 8});
  merge.advance(0, 9);
  merge.advance(1, 5);
  merge.release();
  EXPECT_EQ(store.counters().received, 1u);  // order 2 only
  EXPECT_EQ(merge.waiting(), 1u);
  merge.arrived(1, 0, {0, 2, 3, 0.1f, 0.1f, 0.1f, 0.1f, 6});
  merge.advance(1, 7);
  merge.release();
  EXPECT_EQ(store.counters().received, 2u);  // rank 1 may still send order 7
  merge.advance(1, 9);
  merge.release();
  EXPECT_EQ(store.counters().received, 3u);
  EXPECT_EQ(store.runCount(0), 1u);  // 2, 6, 8 continue one run
}

TEST(OrderedMerge, AStreamOutOfOrderIsALogicError) {
  SegmentStore store(1, 2.0f);
  OrderedMerge merge(store, 2, 0, 64);
  merge.arrived(1, 0, {0, 1, 2, 0, 0, 0, 0.1f, 10});
  EXPECT_THROW(merge.arrived(1, 0, {0, 2, 3, 0, 0, 0, 0.1f, 9}), std::logic_error);
  merge.advance(1, 20);
  EXPECT_THROW(merge.advance(1, 15), std::logic_error);  // a frontier never goes back
  EXPECT_THROW(merge.arrived(1, 0, {0, 4, 5, 0, 0, 0, 0.1f, 19}), std::logic_error);
}
