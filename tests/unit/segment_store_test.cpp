// Per-pixel merging: any arrival order gives the front-to-back composite;
// exact adjacency merges, gaps stay separate runs, opaque runs hide what is behind.
#include "render/segment_store.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

using tetvr::render::SegmentStore;

namespace {
struct Seg {
  float zin, zout, c[4];
};
// Front-to-back composite of segments sorted by depth, in double.
void reference(std::vector<Seg> s, double out[4]) {
  std::sort(s.begin(), s.end(), [](const Seg& a, const Seg& b) { return a.zin < b.zin; });
  double R[4] = {0, 0, 0, 0};
  for (auto& g : s) {
    double t = 1 - R[3];
    for (int k = 0; k < 4; ++k) R[k] += t * g.c[k];
  }
  std::copy(R, R + 4, out);
}
}  // namespace

TEST(SegmentStore, AnyOrderGivesTheSameCompositeAndMergesChains) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.01f, 0.2f);
  // Three chains separated by gaps (a non-convex mesh along one ray).
  std::vector<Seg> segs;
  float z = 1.0f;
  for (int chain = 0; chain < 3; ++chain) {
    for (int i = 0; i < 10; ++i) {
      float a = u(rng);
      segs.push_back({z, z + 0.1f, {0.5f * a, 0.2f * a, 0.1f * a, a}});
      z += 0.1f;
    }
    z += 0.05f;  // gap
  }
  double want[4];
  reference(segs, want);
  for (int trial = 0; trial < 20; ++trial) {
    std::shuffle(segs.begin(), segs.end(), rng);
    SegmentStore st(1, 2.0f);
    for (auto& s : segs) st.insert(0, s.zin, s.zout, s.c[0], s.c[1], s.c[2], s.c[3]);
    EXPECT_EQ(st.runCount(0), 3u);
    EXPECT_EQ(st.counters().merges + st.composited(), segs.size());
    float got[4];
    st.composite(0, got);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(got[k], want[k], 2e-6);
  }
}

TEST(SegmentStore, OpaqueRunDropsWhatIsBehind) {
  SegmentStore st(1, 0.99f);
  st.insert(0, 5, 6, 0.1f, 0.1f, 0.1f, 0.2f);   // behind, arrives first
  st.insert(0, 1, 2, 0.9f, 0.0f, 0.0f, 0.995f); // opaque in front
  EXPECT_EQ(st.runCount(0), 1u);
  st.insert(0, 3, 4, 0.5f, 0.5f, 0.5f, 0.5f);   // hidden: dropped on arrival
  st.insert(0, 0.5f, 1, 0.0f, 0.1f, 0.0f, 0.1f); // in front: merges
  EXPECT_EQ(st.runCount(0), 1u);
  EXPECT_EQ(st.counters().dropped, 2u);
  auto& k = st.counters();
  EXPECT_EQ(k.received, k.merges + k.dropped + st.composited());
  float c[4];
  st.composite(0, c);
  EXPECT_NEAR(c[0], 0.0f + 0.9f * 0.9f, 1e-6);
  EXPECT_NEAR(c[3], 0.1f + 0.9f * 0.995f, 1e-6);
}

// A removed run leaves its depths in the pixel's block (the last run moves
// into its slot, the old last slot stays as it was); the four-wide search
// must not see them.
TEST(SegmentStore, StaleSlotsOfRemovedRunsAreNotMatched) {
  SegmentStore st(1, 2.0f);
  st.insert(0, 0, 1, 0.1f, 0.0f, 0.0f, 0.1f);  // run 0: [0, 1]
  st.insert(0, 2, 3, 0.0f, 0.1f, 0.0f, 0.1f);  // run 1: [2, 3]
  st.insert(0, 1, 2, 0.0f, 0.0f, 0.1f, 0.1f);  // bridges: run 0 = [0, 3]; slot 1 still reads [2, 3]
  ASSERT_EQ(st.runCount(0), 1u);
  st.insert(0, 3, 4, 0.2f, 0.0f, 0.0f, 0.2f);   // continues run 0, not the stale slot 1
  st.insert(0, -1, 0, 0.0f, 0.2f, 0.0f, 0.2f);  // in front of run 0
  EXPECT_EQ(st.runCount(0), 1u);
  std::vector<Seg> all = {{0, 1, {0.1f, 0, 0, 0.1f}},
                          {2, 3, {0, 0.1f, 0, 0.1f}},
                          {1, 2, {0, 0, 0.1f, 0.1f}},
                          {3, 4, {0.2f, 0, 0, 0.2f}},
                          {-1, 0, {0, 0.2f, 0, 0.2f}}};
  double want[4];
  reference(all, want);
  float got[4];
  st.composite(0, got);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(got[k], want[k], 1e-6);
}
