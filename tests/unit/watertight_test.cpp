// Watertight projection: on a convex mesh every covered pixel must end as one
// single merged run (a pixel counted twice, or missed by one cell, leaves two
// runs), and no pixel outside the hull is covered. Jittered nodes make the
// faces general; axis-aligned views of the unjittered grid put pixel centres
// exactly on shared faces, edges and vertices.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "partition/kd_tree.hpp"
#include "render/scan_converter.hpp"
#include "render/segment_store.hpp"
#include "tetvr/generate.hpp"

using namespace tetvr;

namespace {

struct Result {
  size_t covered = 0, multiRun = 0, segments = 0, merges = 0;
};

Result renderRuns(const TetMesh& m, const Camera& cam, int W, int H) {
  TransferFunction tf;
  tf.colors = {{0, 1, 1, 1}, {10, 1, 1, 1}};
  tf.opacity = {{0, 0.01}, {10, 0.01}};
  view::ViewTransform vt(cam, W, H, m.bounds());
  std::vector<view::ProjectedNode> proj;
  std::vector<uint8_t> behind;
  vt.project(m.nodes, proj, behind);
  transfer::PreIntegrator pre(tf);
  const render::SpanContext spans = render::spanContext(vt, pre);
  render::FrameContext fc{&vt, m.nodes.data(), proj.data(), behind.data(), &pre,
                          render::spanKernel(resolveSimdPath(SimdPath::Auto)), &spans};
  render::SegmentStore store(size_t(W) * size_t(H), 2.0f);
  render::ScanCounters k;
  std::vector<RaySegment> scratch;
  auto sink = [&](uint32_t x, uint32_t y, float zin, float zout, const float* c) {
    store.insert(y * uint32_t(W) + x, zin, zout, c[0], c[1], c[2], c[3]);
  };
  for (auto& c : m.cells) render::scanConvertCell(fc, c, nullptr, {}, sink, k, scratch);
  Result r;
  for (uint32_t p = 0; p < uint32_t(W * H); ++p) {
    size_t n = store.runCount(p);
    r.covered += n > 0;
    r.multiRun += n > 1;
  }
  r.segments = k.segments;
  r.merges = store.counters().merges;
  return r;
}

TetMesh jittered(int n, double amount, unsigned seed) {
  TetMesh m = generateKuhnBox(n, {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}, 1.0, {0, 0, 0});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-float(amount) / float(n), float(amount) / float(n));
  for (auto& nd : m.nodes) {
    bool interior = std::fabs(nd.x) < 0.49f && std::fabs(nd.y) < 0.49f && std::fabs(nd.z) < 0.49f;
    if (interior) nd.x += u(rng), nd.y += u(rng), nd.z += u(rng);
  }
  return m;
}

Camera look(Vec3 dir, bool parallel, double dist = 3.0) {
  Camera c;
  c.position = dist * normalize(dir);
  c.viewUp = std::fabs(normalize(dir).z) > 0.9 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
  c.parallel = parallel;
  c.parallelScale = 0.9;
  c.viewAngle = 35;
  return c;
}

}  // namespace

TEST(Watertight, ConvexMeshMergesToOneRunPerPixel) {
  const Vec3 dirs[] = {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {1, 1, 1}, {1, -2, 0.5}, {-0.3, 0.8, -1}};
  for (double jitter : {0.0, 0.3}) {
    TetMesh m = jittered(6, jitter, 11);
    for (const Vec3& d : dirs)
      for (bool par : {true, false}) {
        Result r = renderRuns(m, look(d, par), 97, 89);
        SCOPED_TRACE(testing::Message() << "jitter " << jitter << " dir " << d.x << "," << d.y << "," << d.z
                                        << (par ? " ortho" : " persp"));
        EXPECT_GT(r.covered, 2000u);
        EXPECT_EQ(r.multiRun, 0u) << "pixels whose segments do not meet exactly";
        // Every segment but the first of each pixel merged exactly.
        EXPECT_EQ(r.segments, r.merges + r.covered);
      }
  }
}

TEST(Watertight, PixelCentresOnGridPlanesEdgesAndVertices) {
  // Grid spacing of exactly 8 pixels, pixel centres on every grid line.
  const double a = 32.0 / 65.0;
  TetMesh m = generateKuhnBox(4, {-a, -a, -a}, {a, a, a}, 1.0, {0, 0, 0});
  for (Vec3 d : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, -1), Vec3(1, 1, 1), Vec3(1, 1, 0)}) {
    Camera c = look(d, true);
    c.parallelScale = 1.0;
    Result r = renderRuns(m, c, 65, 65);
    EXPECT_EQ(r.multiRun, 0u);
    EXPECT_EQ(r.segments, r.merges + r.covered);
    if (d.x == 1 && d.y == 0) {
      EXPECT_EQ(r.covered, 32u * 32u);  // [-a, a) in pixel centres
    }
  }
}

TEST(Watertight, CameraInsideClipsAtTheNearPlane) {
  TetMesh m = jittered(6, 0.3, 5);
  for (Vec3 eye : {Vec3(0.05, 0.02, -0.01), Vec3(0.2, -0.3, 0.1)}) {
    Camera c;
    c.position = eye;
    c.focalPoint = eye + Vec3(1, 0.2, -0.1);
    c.viewUp = Vec3(0, 0, 1);
    c.viewAngle = 70;
    Result r = renderRuns(m, c, 64, 64);
    EXPECT_EQ(r.covered, 64u * 64u) << "every ray starts inside the mesh";
    EXPECT_EQ(r.multiRun, 0u);
    c.parallel = true;
    c.parallelScale = 0.15;  // the whole window inside the box
    r = renderRuns(m, c, 64, 64);
    EXPECT_EQ(r.multiRun, 0u);
    EXPECT_EQ(r.covered, 64u * 64u);
  }
}

// Snapping to the fixed-point grid rounds as std::llround (halves away from
// zero), ties and their neighbours included.
TEST(Watertight, FixedPointSnapRoundsLikeLlround) {
  using tetvr::view::ViewTransform;
  using tetvr::view::kFixedOne;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-5000.0, 5000.0);
  std::vector<double> vals = {0.0, -0.0, 1e-300, -1e-300, 1e12, -1e12};
  for (int i = 0; i < 100000; ++i) vals.push_back(u(rng));
  for (int i = -2000; i <= 2000; ++i) {  // ties: (i + 1/2) / kFixedOne, and the doubles beside them
    const double tie = (double(i) + 0.5) / kFixedOne;
    vals.push_back(tie);
    vals.push_back(std::nextafter(tie, 1e9));
    vals.push_back(std::nextafter(tie, -1e9));
  }
  for (double v : vals) ASSERT_EQ(ViewTransform::toFixed(v), std::llround(v * kFixedOne)) << v;
  EXPECT_EQ(ViewTransform::toFixed(std::nan("")), 0);
}
