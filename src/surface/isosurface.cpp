// Marching tetrahedra: the isosurface of a field that is linear in each
// tetrahedron is, in each, a triangle or a quadrilateral whose corners are
// the exact crossings on the edges. A crossing is computed from the edge's
// endpoints in node order, so the cells sharing an edge put its crossing at
// the same point (the surface has no cracks) and share it as one point.
// Native cells are cut on their conforming split into tetrahedra
// (mesh/split_cells.hpp): the isosurface of the piecewise-linear
// interpolant on that split, not of the cell's trilinear field.
#include <unordered_map>

#include "mesh/split_cells.hpp"
#include "tetvr/surface_mesh.hpp"

namespace tetvr {

SurfaceMesh isosurface(const TetMesh& m, const std::vector<float>& values, double value) {
  if (values.size() != m.nodes.size())
    throw InputError("isosurface: " + std::to_string(values.size()) + " values for " + std::to_string(m.nodes.size()) +
                     " nodes");
  SurfaceMesh s;
  s.source = "isosurface";
  std::unordered_map<uint64_t, uint32_t> crossing;  // edge (lo << 32 | hi) -> point
  auto pointOn = [&](uint32_t a, uint32_t b) {
    if (a > b) std::swap(a, b);
    const uint64_t key = (uint64_t(a) << 32) | b;
    auto it = crossing.find(key);
    if (it != crossing.end()) return it->second;
    const double fa = values[a], fb = values[b];
    const double t = (value - fa) / (fb - fa);
    const Node &A = m.nodes[a], &B = m.nodes[b];
    const uint32_t id = uint32_t(s.pointCount());
    s.points.insert(s.points.end(), {float(A.x + t * (double(B.x) - A.x)), float(A.y + t * (double(B.y) - A.y)),
                                     float(A.z + t * (double(B.z) - A.z))});
    s.scalars.push_back(float(value));
    crossing.emplace(key, id);
    return id;
  };
  auto P = [&](uint32_t n) { return Vec3(m.nodes[n].x, m.nodes[n].y, m.nodes[n].z); };
  auto tet = [&](const uint32_t v[4]) {
    uint32_t up[4], down[4];
    int nu = 0, nd = 0;
    for (int i = 0; i < 4; ++i) {
      if (!std::isfinite(values[v[i]])) return;  // (no crossing with a NaN)
      if (values[v[i]] >= value) up[nu++] = v[i];
      else down[nd++] = v[i];
    }
    if (nu == 0 || nd == 0) return;
    // Wind each triangle with its normal towards the higher values.
    const uint32_t higher = up[0];
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
      const Vec3 pa = s.point(a), pb = s.point(b), pc = s.point(c);
      const Vec3 n = cross(pb - pa, pc - pa);
      if (dot(n, P(higher) - (1.0 / 3.0) * (pa + pb + pc)) < 0) std::swap(b, c);
      s.triangles.insert(s.triangles.end(), {a, b, c});
    };
    if (nu == 1 || nd == 1) {
      const uint32_t apex = nu == 1 ? up[0] : down[0];
      const uint32_t* rest = nu == 1 ? down : up;
      tri(pointOn(apex, rest[0]), pointOn(apex, rest[1]), pointOn(apex, rest[2]));
    } else {
      // Two up, two down: the quadrilateral u0d0, u0d1, u1d1, u1d0 (cyclic).
      const uint32_t q0 = pointOn(up[0], down[0]), q1 = pointOn(up[0], down[1]), q2 = pointOn(up[1], down[1]),
                     q3 = pointOn(up[1], down[0]);
      tri(q0, q1, q2);
      tri(q0, q2, q3);
    }
  };
  uint32_t slots[8];
  for (size_t c = 0; c < m.cells.size(); ++c) {
    if (m.cellNodes(c, slots) == 4) tet(slots);
    else mesh::splitNative(slots, [&](const mesh::Tet4& t) { tet(t.v); });
  }
  return s;
}

}  // namespace tetvr
