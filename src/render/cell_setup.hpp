// A cell's set-up for the scan converter: its vertices in canonical (id)
// order, the edge and face tables, exact integer division, and the planes
// of its faces in screen space.
#pragma once
#include <cstdint>

#include "render/int128.hpp"
#include "view/view_transform.hpp"

namespace tetvr::render {

// Sorts four ids ascending; returns +1 for an even permutation, -1 for odd.
// (A sorting network without branches: the ids' order is random.)
inline int sortIds(uint32_t v[4]) {
  unsigned odd = 0;
  auto cs = [&](int a, int b) {
    const uint32_t x = v[a], y = v[b];
    const bool swap = x > y;
    v[a] = swap ? y : x;
    v[b] = swap ? x : y;
    odd ^= unsigned(swap);
  };
  cs(0, 1);
  cs(2, 3);
  cs(0, 2);
  cs(1, 3);
  cs(1, 2);
  return odd ? -1 : 1;
}

// Edge e joins local vertices kEdgeA[e] < kEdgeB[e].
inline constexpr int kEdgeA[6] = {0, 0, 0, 1, 1, 2};
inline constexpr int kEdgeB[6] = {1, 2, 3, 2, 3, 3};
// Face f is opposite vertex f; its vertices i < j < k and edges jk, ik, ij.
inline constexpr int kFaceV[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
inline constexpr int kFaceE[4][3] = {{5, 4, 3}, {5, 2, 1}, {4, 2, 0}, {3, 1, 0}};
// Parity of (face vertices, opposite vertex) relative to (0 1 2 3).
inline constexpr int kFaceSign[4] = {-1, 1, -1, 1};

// Floor and ceiling of a / b for b > 0.
template <class Int = int64_t>
inline Int floorDiv(Int a, Int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}
template <class Int = int64_t>
inline Int ceilDiv(Int a, Int b) {
  return -floorDiv<Int>(-a, b);
}

// The values h and hs over a face, linear in screen space, from its three
// vertices in canonical (id) order: v = v_i + gx (X - X_i) + gy (Y - Y_i) in
// fixed-point units. The two cells sharing a face build it from the same
// inputs (the determinant is an exact integer) and evaluate it the same way,
// so their depths there agree bit for bit and their segments merge exactly.
struct FacePlane {
  static constexpr int64_t kOne = int64_t(1) << view::kFixedShift;
  int64_t X0, Y0;
  double h0, hs0, hgx, hgy, sgx, sgy;
  // The row parts at pixel row y, then the value at column x: h(x, y) is
  // rowH(y) + hgx * dx(x), and the scan converter hoists rowH out of the row.
  double rowH(int y) const { return h0 + hgy * double(int64_t(y) * kOne - Y0); }
  double rowHs(int y) const { return hs0 + sgy * double(int64_t(y) * kOne - Y0); }
  double dx(int x) const { return double(int64_t(x) * kOne - X0); }
  double h(int x, int y) const { return rowH(y) + hgx * dx(x); }
  double hs(int x, int y) const { return rowHs(y) + sgx * dx(x); }
};

template <class Int>
inline FacePlane makeFacePlane(const view::ProjectedNode& pi, const view::ProjectedNode& pj,
                               const view::ProjectedNode& pk) {
  const Int d1x = Int(pj.X) - Int(pi.X), d1y = Int(pj.Y) - Int(pi.Y);
  const Int d2x = Int(pk.X) - Int(pi.X), d2y = Int(pk.Y) - Int(pi.Y);
  const double inv = 1.0 / double(d1x * d2y - d1y * d2x);
  const double D1x = double(d1x), D1y = double(d1y), D2x = double(d2x), D2y = double(d2y);
  const double dhj = pj.h - pi.h, dhk = pk.h - pi.h, dsj = pj.hs - pi.hs, dsk = pk.hs - pi.hs;
  FacePlane p;
  p.X0 = pi.X, p.Y0 = pi.Y, p.h0 = pi.h, p.hs0 = pi.hs;
  p.hgx = (dhj * D2y - dhk * D1y) * inv;
  p.hgy = (D1x * dhk - D2x * dhj) * inv;
  p.sgx = (dsj * D2y - dsk * D1y) * inv;
  p.sgy = (D1x * dsk - D2x * dsj) * inv;
  return p;
}

}  // namespace tetvr::render
