// Built-in scenes.
#pragma once
#include <cstddef>

#include "tetvr/mesh.hpp"

namespace tetvr {

// Flow over a swept, tapered wing with a missile on a pylon under it (like the
// paper's dataset): a graded tetrahedral mesh whose cells shrink by orders of
// magnitude towards the bodies, with holes where the bodies are (non-convex),
// and a smooth Mach-number-like field with a shock, a wake and a tip vortex.
// Deterministic; about `cells` tetrahedra (10K to 10M). `onBody` (optional)
// gets 1 for each node on a body's surface (a node of a cell cut out for a
// body), else 0: the bodies' walls are the boundary faces with every node on
// a body (`--surface boundary:body=1`).
TetMesh generateWing(size_t cells, std::vector<uint8_t>* onBody = nullptr);

// A box [lo, hi] of n^3 cubes, each split into six tetrahedra around its main
// diagonal (Kuhn), conforming, with scalar s = c0 + g . x.
TetMesh generateKuhnBox(int n, Vec3 lo, Vec3 hi, double c0, Vec3 g);

}  // namespace tetvr
