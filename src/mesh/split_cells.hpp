// The conforming split of native cells into tetrahedra (`--split-cells`,
// RenderOptions::splitCells, and self-intersecting cells): every
// quadrilateral face is split along the diagonal through its smallest node
// index, so two cells sharing it split it the same way when their node
// indices are canonical (global ids); a hexahedron or wedge becomes the cone
// from its smallest node over the faces that do not contain it, a pyramid
// its base split with a cone from the apex.
#pragma once
#include <algorithm>
#include <cstdint>

namespace tetvr::mesh {

struct Tet4 {
  uint32_t v[4];
};

// Emits the two triangles of quad (a b c d) split through its smallest id.
template <class F>
inline void splitQuad(uint32_t a, uint32_t b, uint32_t c, uint32_t d, F&& tri) {
  uint32_t m = std::min(std::min(a, b), std::min(c, d));
  if (m == a || m == c) {
    tri(a, b, c);
    tri(a, c, d);
  } else {
    tri(b, c, d);
    tri(b, d, a);
  }
}

inline constexpr int kHexFaces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

// Splits a native cell (eight slots, tetvr::nativeSlots) into tetrahedra:
// the cone from its smallest node over the faces without it, each
// quadrilateral face along the diagonal through its smallest node. Faces
// collapsed by repeated nodes (a wedge's or pyramid's) are triangles or
// vanish; tetrahedra of zero volume are dropped by the caller.
template <class F>
inline void splitNative(const uint32_t slot[8], F&& emit) {
  if (slot[4] == slot[5] && slot[4] == slot[6] && slot[4] == slot[7]) {  // a pyramid: its base split, a cone from the apex
    splitQuad(slot[0], slot[1], slot[2], slot[3], [&](uint32_t a, uint32_t b, uint32_t c) { emit(Tet4{{a, b, c, slot[4]}}); });
    return;
  }
  uint32_t m = *std::min_element(slot, slot + 8);
  for (auto& f : kHexFaces) {
    uint32_t q[4] = {slot[f[0]], slot[f[1]], slot[f[2]], slot[f[3]]};
    bool has = false;
    for (uint32_t v : q) has |= v == m;
    if (has) continue;
    // The distinct nodes of the face in cyclic order.
    uint32_t d[4];
    int n = 0;
    for (int i = 0; i < 4; ++i)
      if (q[i] != q[(i + 3) % 4]) d[n++] = q[i];
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) { emit(Tet4{{m, a, b, c}}); };
    if (n == 3) tri(d[0], d[1], d[2]);
    else if (n == 4) splitQuad(d[0], d[1], d[2], d[3], tri);
  }
}

}  // namespace tetvr::mesh
