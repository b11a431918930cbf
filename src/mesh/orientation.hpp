// A tetrahedron's orientation and the zero-volume rule, shared by
// tetrahedralize() and the renderer's assembly of a caller's cells.
#pragma once
#include <algorithm>
#include <cmath>
#include <utility>

#include "mesh/cell_map.hpp"
#include "tetvr/types.hpp"
#include "tetvr/vec3.hpp"

namespace tetvr::mesh {

enum class Orientation { Positive, Inverted, ZeroVolume, SelfIntersecting };

// Classifies `cell` on the (float) node positions; an inverted cell is made
// positive by swapping its second and third vertices. Zero volume: |det| at
// most 1e-10 of the longest edge cubed.
inline Orientation orient(const Node* nodes, Cell& cell) {
  Vec3 p[4];
  for (int k = 0; k < 4; ++k) p[k] = Vec3(nodes[cell.v[k]].x, nodes[cell.v[k]].y, nodes[cell.v[k]].z);
  const double det = dot(cross(p[1] - p[0], p[2] - p[0]), p[3] - p[0]);
  double l2 = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) l2 = std::max(l2, dot(p[b] - p[a], p[b] - p[a]));
  if (!(std::fabs(det) > 1e-10 * l2 * std::sqrt(l2))) return Orientation::ZeroVolume;
  if (det < 0) {
    std::swap(cell.v[1], cell.v[2]);
    return Orientation::Inverted;
  }
  return Orientation::Positive;
}

// A native cell (eight slots, see tetvr::nativeSlots) by the sign of its
// Jacobian determinant at its corners and centre: all positive: Positive;
// all negative: Inverted (the slots are re-ordered to mirror the reference
// cell, which makes it positive); all within 1e-10 of the longest edge
// cubed: ZeroVolume; both signs: SelfIntersecting (the map folds over
// itself). A pyramid's apex, where the map is singular, is left out.
inline Orientation orientNative(const Node* nodes, int vtkType, uint32_t slot[8]) {
  const CellShape shape = shapeOf(vtkType);
  double x[8][3], a[8][3];
  for (int k = 0; k < 8; ++k) x[k][0] = nodes[slot[k]].x, x[k][1] = nodes[slot[k]].y, x[k][2] = nodes[slot[k]].z;
  monomials<3>(shape, x, a);
  double l2 = 0;
  for (int p = 0; p < 8; ++p)
    for (int q = p + 1; q < 8; ++q) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += (x[q][c] - x[p][c]) * (x[q][c] - x[p][c]);
      l2 = std::max(l2, d2);
    }
  const double tiny = 1e-10 * l2 * std::sqrt(l2);
  const double(*corner)[3] = cornersOf(shape);
  int pos = 0, neg = 0;
  auto test = [&](const double r[3]) {
    double px[3], J[3][3];
    evalMap(a, r, px, J);
    const double d = det3(J);
    pos += d > tiny;
    neg += d < -tiny;
  };
  const int corners = vtkType == 14 ? 4 : 8;  // (a pyramid's apex is singular)
  for (int k = 0; k < corners; ++k) test(corner[k]);
  const double centre[3] = {shape == CellShape::Prism ? 1.0 / 3 : 0.5, shape == CellShape::Prism ? 1.0 / 3 : 0.5, 0.5};
  test(centre);
  if (pos && neg) return Orientation::SelfIntersecting;
  if (!pos && !neg) return Orientation::ZeroVolume;
  if (neg && !pos) {
    // Mirror the reference cell: swap its first two axes (a wedge: swap its
    // triangle's second and third nodes).
    const uint32_t s[8] = {slot[0], slot[1], slot[2], slot[3], slot[4], slot[5], slot[6], slot[7]};
    static constexpr int kTrilinearMirror[8] = {0, 3, 2, 1, 4, 7, 6, 5};
    static constexpr int kPrismMirror[8] = {0, 2, 1, 1, 4, 6, 5, 5};
    const int* m = shape == CellShape::Prism ? kPrismMirror : kTrilinearMirror;
    for (int k = 0; k < 8; ++k) slot[k] = s[m[k]];
    return Orientation::Inverted;
  }
  return Orientation::Positive;
}

}  // namespace tetvr::mesh
