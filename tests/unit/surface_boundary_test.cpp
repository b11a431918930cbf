// Boundary extraction against counts and areas known in closed form, its
// wall and cell selections, seams of duplicated points, native cells, and
// the boundary over P in-process ranks against the whole mesh's (a face
// two ranks share is not boundary).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <set>

#include "comm/local_transport.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/surface_mesh.hpp"
#include "surface_area.hpp"

using namespace tetvr;

namespace {

using test::surfaceArea;

// Every triangle's normal points away from `inside`.
int inwardTriangles(const SurfaceMesh& s, Vec3 inside) {
  int bad = 0;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const uint32_t* v = &s.triangles[3 * t];
    const Vec3 n = cross(s.point(v[1]) - s.point(v[0]), s.point(v[2]) - s.point(v[0]));
    const Vec3 c = (1.0 / 3) * (s.point(v[0]) + s.point(v[1]) + s.point(v[2]));
    bad += dot(n, c - inside) <= 0;
  }
  return bad;
}

// A triangle as its sorted corners: the same triangle from any rank.
using Tri = std::array<std::array<float, 3>, 3>;
std::multiset<Tri> triangleSet(const SurfaceMesh& s) {
  std::multiset<Tri> out;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    Tri tri;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = s.triangles[3 * t + size_t(k)];
      tri[size_t(k)] = {s.points[3 * v], s.points[3 * v + 1], s.points[3 * v + 2]};
    }
    std::sort(tri.begin(), tri.end());
    out.insert(tri);
  }
  return out;
}

// n^3 unit-spaced hexahedra on [0, n]^3 (VTK order), point field x.
TetMesh hexBox(int n) {
  TetMesh m;
  const int k = n + 1;
  for (int z = 0; z < k; ++z)
    for (int y = 0; y < k; ++y)
      for (int x = 0; x < k; ++x) m.nodes.push_back({float(x), float(y), float(z), float(x)});
  auto id = [&](int x, int y, int z) { return uint32_t((z * k + y) * k + x); };
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const uint32_t v[8] = {id(x, y, z),     id(x + 1, y, z),     id(x + 1, y + 1, z),     id(x, y + 1, z),
                               id(x, y, z + 1), id(x + 1, y, z + 1), id(x + 1, y + 1, z + 1), id(x, y + 1, z + 1)};
        m.cells.push_back({{v[0], v[1], v[2], v[3]}});
        m.cellTail.push_back({{v[4], v[5], v[6], v[7]}});
        m.cellTypes.push_back(12);
      }
  return m;
}

}  // namespace

// n^3 cubes, six tetrahedra each: the boundary is 6 n^2 squares, two
// triangles each, of total area 6 (the unit cube), all facing out.
TEST(SurfaceBoundary, KuhnBoxHasTwoTrianglesPerBoundarySquare) {
  for (int n : {1, 3, 5}) {
    const TetMesh m = generateKuhnBox(n, {0, 0, 0}, {1, 1, 1}, 0, {1, 0, 0});
    const SurfaceMesh s = boundarySurface(m);
    EXPECT_EQ(s.triangleCount(), size_t(12 * n * n)) << "n " << n;
    EXPECT_EQ(s.pointCount(), size_t(6 * n * n + 2));  // the cube's surface grid: V = E - F + 2 on the sphere
    EXPECT_NEAR(surfaceArea(s), 6.0, 1e-5);
    EXPECT_EQ(inwardTriangles(s, {0.5, 0.5, 0.5}), 0);
    s.validate();
  }
}

// Hexahedra: their quadrilateral faces as two triangles each.
TEST(SurfaceBoundary, HexahedraGiveTwoTrianglesPerQuad) {
  const TetMesh m = hexBox(4);
  const SurfaceMesh s = boundarySurface(m);
  EXPECT_EQ(s.triangleCount(), size_t(12 * 16));
  EXPECT_NEAR(surfaceArea(s), 6.0 * 16, 1e-4);
  EXPECT_EQ(inwardTriangles(s, {2, 2, 2}), 0);
}

// A wedge (three quads, two triangles) and a pyramid (one quad, four
// triangles) in their eight-slot form (tetvr::nativeSlots).
TEST(SurfaceBoundary, WedgeAndPyramidFaces) {
  TetMesh w;
  w.nodes = {{0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {1, 0, 1, 0}, {0, 1, 1, 0}};
  w.cells.push_back({{0, 1, 2, 2}});
  w.cellTail.push_back({{3, 4, 5, 5}});
  w.cellTypes.push_back(13);
  const SurfaceMesh ws = boundarySurface(w);
  EXPECT_EQ(ws.triangleCount(), 8u);
  EXPECT_NEAR(surfaceArea(ws), 0.5 + 0.5 + 1 + 1 + std::sqrt(2.0), 1e-6);
  TetMesh p;
  p.nodes = {{0, 0, 0, 0}, {1, 0, 0, 0}, {1, 1, 0, 0}, {0, 1, 0, 0}, {0.5f, 0.5f, 1, 0}};
  p.cells.push_back({{0, 1, 2, 3}});
  p.cellTail.push_back({{4, 4, 4, 4}});
  p.cellTypes.push_back(14);
  const SurfaceMesh ps = boundarySurface(p);
  EXPECT_EQ(ps.triangleCount(), 6u);
  EXPECT_NEAR(surfaceArea(ps), 1 + 4 * 0.5 * std::sqrt(1.25), 1e-6);
  EXPECT_EQ(inwardTriangles(ps, {0.5, 0.5, 0.3}), 0);
}

// A seam: the cells on one side of x = 0.5 use their own copies of the
// points there (as an O-grid's seam does). Faces are matched by their
// coordinates, so the seam makes no inner boundary.
TEST(SurfaceBoundary, DuplicatedSeamPointsMakeNoInnerBoundary) {
  TetMesh m = generateKuhnBox(4, {0, 0, 0}, {1, 1, 1}, 0, {1, 0, 0});
  std::vector<uint32_t> copy(m.nodes.size(), UINT32_MAX);
  for (auto& c : m.cells) {
    double cx = 0;
    for (uint32_t v : c.v) cx += m.nodes[v].x / 4;
    if (cx < 0.5) continue;
    for (uint32_t& v : c.v)
      if (m.nodes[v].x == 0.5f) {
        if (copy[v] == UINT32_MAX) copy[v] = uint32_t(m.nodes.size()), m.nodes.push_back(m.nodes[v]);
        v = copy[v];
      }
  }
  const SurfaceMesh s = boundarySurface(m);
  EXPECT_EQ(s.triangleCount(), size_t(12 * 16));
  EXPECT_NEAR(surfaceArea(s), 6.0, 1e-5);
}

// A wall by a point field: the faces whose nodes all have x = 0 (one side of
// the box), or x in [0.75, 1] (one side: the faces with x in that range on
// the other sides also qualify where all their nodes do).
TEST(SurfaceBoundary, PointFieldSelectsAWall) {
  const int n = 4;
  const TetMesh m = generateKuhnBox(n, {0, 0, 0}, {1, 1, 1}, 0, {1, 0, 0});
  std::vector<float> x;
  for (const Node& v : m.nodes) x.push_back(v.x);
  BoundarySelection sel;
  sel.values = &x;
  sel.lo = sel.hi = 0;
  const SurfaceMesh wall = boundarySurface(m, sel);
  EXPECT_EQ(wall.triangleCount(), size_t(2 * n * n));
  EXPECT_NEAR(surfaceArea(wall), 1.0, 1e-6);
  for (float v : wall.scalars) EXPECT_EQ(v, 0.0f);
  sel.lo = 0.75, sel.hi = 1;
  const SurfaceMesh band = boundarySurface(m, sel);
  // The side x = 1 (n^2 squares) and the last column of squares on the four sides beside it.
  EXPECT_EQ(band.triangleCount(), size_t(2 * n * n + 4 * 2 * n));
  EXPECT_NEAR(surfaceArea(band), 1.0 + 4 * 0.25, 1e-6);
}

// The boundary of chosen cells (a cell field, as ParaView's Threshold then
// Extract Surface): the cells with x < 1/2 make the half box [0, 1/2] x [0, 1]^2.
TEST(SurfaceBoundary, CellFieldSelectsTheBoundaryOfThoseCells) {
  const int n = 4;
  const TetMesh m = generateKuhnBox(n, {0, 0, 0}, {1, 1, 1}, 0, {1, 0, 0});
  std::vector<float> cx;
  for (const Cell& c : m.cells) {
    double x = 0;
    for (uint32_t v : c.v) x += m.nodes[v].x / 4;
    cx.push_back(float(x));
  }
  BoundarySelection sel;
  sel.cellValues = &cx;
  sel.lo = -1, sel.hi = 0.5;
  const SurfaceMesh s = boundarySurface(m, sel);
  EXPECT_EQ(s.triangleCount(), size_t(2 * (2 * n * n + 4 * n * n / 2)));
  EXPECT_NEAR(surfaceArea(s), 2 * 1.0 + 4 * 0.5, 1e-6);
  EXPECT_EQ(inwardTriangles(s, {0.25, 0.5, 0.5}), 0);
}

// Over P ranks, each holding every P-th cell (so most faces are shared
// between ranks), the union of the ranks' boundaries is the one-process
// boundary, each triangle once, and the counts are the closed form's.
TEST(SurfaceBoundary, DistributedBoundaryEqualsTheWholeMeshBoundary) {
  const int n = 3;
  const TetMesh whole = generateKuhnBox(n, {-1, -1, -1}, {1, 1, 1}, 0, {1, 0, 0});
  const std::multiset<Tri> want = triangleSet(boundarySurface(whole));
  ASSERT_EQ(want.size(), size_t(12 * n * n));
  for (int P : {2, 3, 4, 7}) {
    std::vector<SurfaceMesh> parts(static_cast<size_t>(P));
    comm::LocalGroup::run(P, [&](Transport& t) {
      TetMesh mine;
      mine.nodes = whole.nodes;  // (unused nodes are harmless)
      for (size_t c = size_t(t.rank()); c < whole.cells.size(); c += size_t(P)) mine.cells.push_back(whole.cells[c]);
      parts[size_t(t.rank())] = boundarySurface(mine, {}, &t);
    });
    std::multiset<Tri> got;
    for (const auto& s : parts)
      for (const Tri& tri : triangleSet(s)) got.insert(tri);
    EXPECT_EQ(got, want) << P << " ranks";
  }
}

// The wing's bodies: the generator tags their walls' nodes; the faces with
// every node tagged are the holes' boundary: surfaces inside the box, closed
// (every edge shared by an even number of triangles: two, or four where two
// cut-out cells meet along an edge alone) but where the wing's root meets
// the symmetry plane y = 0.
TEST(SurfaceBoundary, WingBodiesAreTheTaggedWalls) {
  std::vector<uint8_t> body;
  const TetMesh m = generateWing(12000, &body);
  ASSERT_EQ(body.size(), m.nodes.size());
  std::vector<float> tag(body.begin(), body.end());
  BoundarySelection sel;
  sel.values = &tag;
  sel.lo = sel.hi = 1;
  const SurfaceMesh walls = boundarySurface(m, sel);
  const SurfaceMesh all = boundarySurface(m);
  ASSERT_GT(walls.triangleCount(), 100u);
  EXPECT_LT(walls.triangleCount(), all.triangleCount());
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t t = 0; t < walls.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = walls.triangles[3 * t + size_t(k)], b = walls.triangles[3 * t + size_t((k + 1) % 3)];
      ++edges[std::minmax(a, b)];
    }
  for (const auto& [e, c] : edges)
    if (walls.points[3 * e.first + 1] != 0.0f || walls.points[3 * e.second + 1] != 0.0f) {
      EXPECT_EQ(c % 2, 0) << "wall edge " << e.first << "-" << e.second << " used " << c << " times";
    }
  // All inside the domain [-2, 4.5] x [0, 3] x [-2, 2], none on its sides.
  const Bounds b = walls.bounds();
  EXPECT_GT(b.lo.x, -1.9);
  EXPECT_LT(b.hi.x, 4.4);
  EXPECT_GT(b.lo.z, -1.9);
}
