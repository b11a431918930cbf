// Surfaces and depth under MPI (issue 24): each rank passes its own part of
// an opaque layer (its rows y = rank mod P, with their colours) and its share
// of the semi-transparent fragments, with depth out. Rank 0's image must
// equal the single-process image of the whole geometry within 1e-6 (the
// k-d tree depends on the rank count, as without surfaces), its depth within
// 1e-5 of the diagonal, and the float64 reference within 5e-5; the layer
// given on rank 0 alone must give the same image bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>

#include "mpi/mpi_gtest_main.hpp"
#include "reference/reference_integrator.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/surfaces.hpp"

using namespace tetvr;

namespace {
// The distance along each contract ray to a sphere (+inf: missed).
double sphereHit(const test::Ray& r, Vec3 c, double radius) {
  const Vec3 o = r.origin - c;
  const double b = dot(o, r.dir), disc = b * b - (dot(o, o) - radius * radius);
  if (disc < 0) return std::numeric_limits<double>::infinity();
  const double t0 = -b - std::sqrt(disc), t1 = -b + std::sqrt(disc);
  return t0 >= 0 ? t0 : t1 >= 0 ? t1 : std::numeric_limits<double>::infinity();
}
}  // namespace

TEST(Surfaces, SplitLayersAndFragmentsGiveTheSingleProcessImage) {
  Transport& w = test::world();
  const int P = w.size(), me = w.rank();
  const TetMesh mesh = generateWing(15000);
  const Bounds b = mesh.bounds();
  TransferFunction tf = defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal());
  Camera cam = presetCamera("iso", b, false);
  cam.focalPoint = Vec3(0.5, 0.8, 0.0);
  cam.zoom(2.0);
  const int W = 56, H = 48;
  FrameGeometry whole;
  whole.opaque = OpaqueLayer(W, H);
  whole.opaque.rgba.resize(size_t(W) * size_t(H) * 4);
  whole.depthOutOpacity = 0.3;
  test::ReferenceSurfaces ref;
  ref.stop.resize(size_t(W) * size_t(H));
  ref.color.resize(whole.opaque.rgba.size());
  ref.depthOutOpacity = whole.depthOutOpacity;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * size_t(W) + size_t(x);
      const test::Ray r = test::pixelRay(cam, W, H, x, y);
      whole.opaque.distance[p] = float(sphereHit(r, Vec3(0.5, 0.7, 0.0), 0.35));
      ref.stop[p] = double(whole.opaque.distance[p]);
      const float c[4] = {0.8f * float(x) / float(W), 0.3f, 0.5f * float(y) / float(H), 0.9f};
      for (int k = 0; k < 4; ++k) whole.opaque.rgba[p * 4 + size_t(k)] = c[k], ref.color[p * 4 + size_t(k)] = double(c[k]);
      const double t = sphereHit(r, Vec3(0.45, 0.75, 0.05), 0.5);
      if (std::isfinite(t)) {
        const float a = 0.35f;
        whole.fragments.push_back({packPixel(uint32_t(x), uint32_t(y)), float(t), a * 0.2f, a * 0.9f, a * 0.4f, a});
        ref.fragments.push_back({x, y, double(float(t)), {double(a * 0.2f), double(a * 0.9f), double(a * 0.4f), double(a)}});
      }
    }
  // This rank's share: its rows of the layer (elsewhere +inf), every P-th fragment.
  FrameGeometry mine;
  mine.depthOutOpacity = whole.depthOutOpacity;
  mine.opaque = OpaqueLayer(W, H);
  mine.opaque.rgba.assign(whole.opaque.rgba.size(), 0.0f);
  for (int y = me; y < H; y += P)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * size_t(W) + size_t(x);
      mine.opaque.distance[p] = whole.opaque.distance[p];
      for (int k = 0; k < 4; ++k) mine.opaque.rgba[p * 4 + size_t(k)] = whole.opaque.rgba[p * 4 + size_t(k)];
    }
  for (size_t i = size_t(me); i < whole.fragments.size(); i += size_t(P)) mine.fragments.push_back(whole.fragments[i]);
  RenderOptions o;
  o.width = W, o.height = H, o.regions = 16, o.earlyTermination = 1.0, o.threads = 1;
  o.distribution = Distribution::RoundRobin;
  MeshPart part = me == 0 ? viewAsPart(mesh) : MeshPart{};
  Renderer r(part, o, &w);
  FrameStats st;
  const Image split = r.render(cam, tf, mine, &st);
  FrameGeometry rootOnly;
  rootOnly.depthOutOpacity = whole.depthOutOpacity;
  const Image onRoot = r.render(cam, tf, me == 0 ? whole : rootOnly);
  if (me != 0) return;
  EXPECT_EQ(split.rgba, onRoot.rgba) << "the layer split over the ranks or on rank 0";
  EXPECT_EQ(split.depth, onRoot.depth);
  RenderOptions one = o;
  one.distribution = Distribution::AsGiven;
  const Image single = Renderer(mesh, one).render(cam, tf, whole);
  const ImageDiff d = diffImages(split, single);
  EXPECT_LE(d.maxAbs, 1e-6) << "P=" << P << ": against the single-process image";
  ASSERT_EQ(split.depth.size(), single.depth.size());
  size_t finite = 0;
  for (size_t p = 0; p < single.depth.size(); ++p) {
    ASSERT_EQ(std::isfinite(split.depth[p]), std::isfinite(single.depth[p])) << "pixel " << p;
    if (!std::isfinite(single.depth[p])) continue;
    ++finite;
    EXPECT_NEAR(split.depth[p], single.depth[p], 1e-5 * b.diagonal()) << "pixel " << p;
  }
  EXPECT_GT(finite, size_t(W * H / 10));
  const Image want = test::referenceRender(mesh, cam, tf, W, H, ref);
  const ImageDiff dr = diffImages(split, want);
  EXPECT_LE(dr.maxAbs, 5e-5) << "against the float64 reference (PSNR " << dr.psnr << ")";
  std::cout << "P=" << P << ": max " << d.maxAbs << " against one process, " << dr.maxAbs
            << " against the reference; segments culled behind the surface on rank 0: " << st.culledBehindSurface
            << ", cells " << st.cellsBehindSurface << "\n";
}
