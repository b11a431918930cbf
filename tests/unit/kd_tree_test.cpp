// The cooperative k-d tree on one rank: regions partition the cells, each
// cell's centroid lies in its region's box, true bounds contain the cells, and
// the view order is a visibility order of the cut boxes.
#include "partition/kd_tree.hpp"

#include <gtest/gtest.h>

#include "tetvr/generate.hpp"

using namespace tetvr;

TEST(KdTree, RegionsPartitionTheCells) {
  TetMesh m = generateWing(20000);
  size_t n = m.cells.size();
  SerialTransport serial;
  for (int R : {1, 7, 64}) {
    TetMesh copy = m;
    auto tree = partition::buildKdTree(copy, R, serial);
    EXPECT_EQ(int(tree.regions.size()), R);
    ASSERT_EQ(copy.cells.size(), n);
    uint32_t next = 0;
    for (auto& r : tree.regions) {
      EXPECT_EQ(r.begin, next);  // contiguous, covering every cell once
      next = r.end;
      EXPECT_EQ(double(r.end - r.begin), r.globalCells);
      for (uint32_t c = r.begin; c < r.end; ++c) {
        double cen[3] = {0, 0, 0};
        for (uint32_t v : copy.cells[c].v)
          for (int a = 0; a < 3; ++a) {
            cen[a] += (&copy.nodes[v].x)[a] / 4.0;
            EXPECT_GE((&copy.nodes[v].x)[a], r.cellBounds.lo[a]);
            EXPECT_LE((&copy.nodes[v].x)[a], r.cellBounds.hi[a]);
          }
        for (int a = 0; a < 3; ++a) {
          EXPECT_GE(float(cen[a]), float(r.box.lo[a]) - 1e-6f);
          EXPECT_LE(float(cen[a]), float(r.box.hi[a]) + 1e-6f);
        }
      }
    }
    EXPECT_EQ(next, n);
    // Balanced: the median splits keep regions within a small factor of each other.
    double lo = 1e300, hi = 0;
    for (auto& r : tree.regions) lo = std::min(lo, r.globalCells), hi = std::max(hi, r.globalCells);
    EXPECT_LT(hi / lo, 3.0);
  }
}

// A box A must come before box B when A can occlude B: where they touch
// along an axis plane (and overlap in the other two axes), the one on the
// eye's side (perspective) or nearer along the view direction
// (orthographic) comes first. The wing-and-missile scene is not convex.
static void expectVisibilityOrder(const partition::KdTree& tree, const Vec3& eye, const Vec3& forward, bool parallel,
                           const std::string& what) {
  auto order = tree.viewOrder(eye, forward, parallel);
  ASSERT_EQ(order.size(), tree.regions.size()) << what;
  std::vector<int> pos(order.size());
  for (size_t i = 0; i < order.size(); ++i) pos[size_t(order[i])] = int(i);
  int pairs = 0;
  for (size_t a = 0; a < order.size(); ++a)
    for (size_t b = 0; b < order.size(); ++b) {
      const Bounds &A = tree.regions[a].box, &B = tree.regions[b].box;
      for (int ax = 0; ax < 3; ++ax) {
        bool overlapOthers = true;
        for (int o = 0; o < 3; ++o)
          if (o != ax) overlapOthers &= A.lo[o] < B.hi[o] && B.lo[o] < A.hi[o];
        if (!overlapOthers || A.hi[ax] != B.lo[ax]) continue;  // A below B along ax
        const bool aFirst = parallel ? forward[ax] > 0 : eye[ax] <= A.hi[ax];
        if (parallel && forward[ax] == 0) continue;  // side by side: either order
        ++pairs;
        if (aFirst) EXPECT_LT(pos[a], pos[b]) << what << ": regions " << a << ", " << b << " along axis " << ax;
        else EXPECT_LT(pos[b], pos[a]) << what << ": regions " << b << ", " << a << " along axis " << ax;
      }
    }
  EXPECT_GT(pairs, 20) << what << ": too few touching regions to test the order";
}

TEST(KdTree, ViewOrderIsAVisibilityOrder) {
  TetMesh m = generateWing(20000);
  SerialTransport serial;
  auto tree = partition::buildKdTree(m, 64, serial);
  int i = 0;
  for (Vec3 eye : {Vec3(-5, 0.5, 0.2), Vec3(1, 10, -3), Vec3(0.3, 0.8, 0.0)})  // the last inside the scene
    expectVisibilityOrder(tree, eye, Vec3(), false, "perspective, eye " + std::to_string(i++));
  i = 0;
  for (Vec3 dir : {Vec3(1, 0, 0), Vec3(-1, 0.3, 0.2), Vec3(0.2, -1, 0.7), Vec3(0, 0, -1)})
    expectVisibilityOrder(tree, Vec3(), normalize(dir), true, "orthographic, direction " + std::to_string(i++));
}
