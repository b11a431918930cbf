// Marching tetrahedra against the exact isosurface of a linear field: a
// plane. Every vertex lies on it, the area is the plane's section of the box
// in closed form, and the surface has no cracks (each edge inside the box is
// shared by two triangles).
#include <gtest/gtest.h>

#include <map>

#include "tetvr/generate.hpp"
#include "tetvr/surface_mesh.hpp"
#include "surface_area.hpp"

using namespace tetvr;

namespace {

using test::surfaceArea;

std::vector<float> nodeValues(const TetMesh& m) {
  std::vector<float> v;
  for (const Node& n : m.nodes) v.push_back(n.s);
  return v;
}

// Edges of the surface not on the box's sides are used twice.
void expectNoCracks(const SurfaceMesh& s, double lo, double hi) {
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t t = 0; t < s.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) ++edges[std::minmax(s.triangles[3 * t + size_t(k)], s.triangles[3 * t + size_t((k + 1) % 3)])];
  auto onSide = [&](uint32_t p) {
    for (int j = 0; j < 3; ++j)
      if (std::abs(s.points[3 * p + size_t(j)] - lo) < 1e-6 || std::abs(s.points[3 * p + size_t(j)] - hi) < 1e-6) return true;
    return false;
  };
  for (const auto& [e, c] : edges)
    if (!(onSide(e.first) && onSide(e.second))) {
      EXPECT_EQ(c, 2) << "edge " << e.first << "-" << e.second;
    }
}

}  // namespace

// s = x + y on the unit cube: the isosurface s = 0.93 is the rectangle
// x + y = 0.93, 0 <= z <= 1, of area 0.93 sqrt(2).
TEST(SurfaceIsosurface, LinearFieldGivesTheExactPlane) {
  const TetMesh m = generateKuhnBox(5, {0, 0, 0}, {1, 1, 1}, 0, {1, 1, 0});
  const SurfaceMesh s = isosurface(m, nodeValues(m), 0.93);
  ASSERT_GT(s.triangleCount(), 0u);
  for (size_t i = 0; i < s.pointCount(); ++i) EXPECT_NEAR(s.points[3 * i] + s.points[3 * i + 1], 0.93, 1e-6);
  EXPECT_NEAR(surfaceArea(s), 0.93 * std::sqrt(2.0), 1e-5);
  expectNoCracks(s, 0, 1);
  // Each triangle faces the higher values (+x +y).
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const uint32_t* v = &s.triangles[3 * t];
    const Vec3 n = cross(s.point(v[1]) - s.point(v[0]), s.point(v[2]) - s.point(v[0]));
    if (length(n) > 1e-9) {
      EXPECT_GT(n.x + n.y, 0);
    }
  }
}

// s = x + y + z: the section at s = 1.5 is the regular hexagon of side
// sqrt(2)/2, area (3 sqrt(3) / 2) (1/2) = 3 sqrt(3) / 4.
TEST(SurfaceIsosurface, TiltedPlaneHexagon) {
  const TetMesh m = generateKuhnBox(6, {0, 0, 0}, {1, 1, 1}, 0, {1, 1, 1});
  const SurfaceMesh s = isosurface(m, nodeValues(m), 1.5 + 1e-4);
  for (size_t i = 0; i < s.pointCount(); ++i)
    EXPECT_NEAR(s.points[3 * i] + s.points[3 * i + 1] + s.points[3 * i + 2], 1.5 + 1e-4, 2e-6);
  // (the area at 1.5 + d differs from the hexagon's by O(d^2))
  EXPECT_NEAR(surfaceArea(s), 3 * std::sqrt(3.0) / 4, 1e-5);
  expectNoCracks(s, 0, 1);
}

// On hexahedra (cut on the conforming split) a linear field's isosurface is
// the same exact plane.
TEST(SurfaceIsosurface, NativeHexahedraOnTheirSplit) {
  TetMesh m;
  const int n = 3, k = n + 1;
  for (int z = 0; z < k; ++z)
    for (int y = 0; y < k; ++y)
      for (int x = 0; x < k; ++x) m.nodes.push_back({float(x) / n, float(y) / n, float(z) / n, 0});
  for (auto& v : m.nodes) v.s = 2 * v.x - v.z;
  auto id = [&](int x, int y, int z) { return uint32_t((z * k + y) * k + x); };
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        m.cells.push_back({{id(x, y, z), id(x + 1, y, z), id(x + 1, y + 1, z), id(x, y + 1, z)}});
        m.cellTail.push_back({{id(x, y, z + 1), id(x + 1, y, z + 1), id(x + 1, y + 1, z + 1), id(x, y + 1, z + 1)}});
        m.cellTypes.push_back(12);
      }
  // 2x - z = 0.4 on the unit cube: x from 0.2 to 0.7, a rectangle of width
  // |(0.5, 0, 1)| = sqrt(1.25) and depth 1.
  const SurfaceMesh s = isosurface(m, nodeValues(m), 0.4);
  for (size_t i = 0; i < s.pointCount(); ++i) EXPECT_NEAR(2 * s.points[3 * i] - s.points[3 * i + 2], 0.4, 1e-6);
  EXPECT_NEAR(surfaceArea(s), std::sqrt(1.25), 1e-5);
  expectNoCracks(s, 0, 1);
}

TEST(SurfaceIsosurface, ValueOutsideTheRangeIsEmptyAndCountsAreChecked) {
  const TetMesh m = generateKuhnBox(2, {0, 0, 0}, {1, 1, 1}, 0, {1, 0, 0});
  EXPECT_EQ(isosurface(m, nodeValues(m), 5.0).triangleCount(), 0u);
  EXPECT_THROW(isosurface(m, std::vector<float>(3, 0.0f), 0.5), InputError);
}
