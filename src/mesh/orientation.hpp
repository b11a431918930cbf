// A tetrahedron's orientation and the zero-volume rule, shared by
// tetrahedralize() and the renderer's assembly of a caller's cells.
#pragma once
#include <algorithm>
#include <cmath>
#include <utility>

#include "tetvr/types.hpp"
#include "tetvr/vec3.hpp"

namespace tetvr::mesh {

enum class Orientation { Positive, Inverted, ZeroVolume };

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

}  // namespace tetvr::mesh
