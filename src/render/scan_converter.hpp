// Cell projection: a tetrahedron becomes one ray segment per pixel centre
// inside its projection.
//
// Watertightness. Vertices are sorted by global node id, so every edge and
// face is seen in the same canonical order by the cells that share it. Edge
// functions are exact integers on the fixed-point screen positions (each node
// projected once), and a pixel centre on an edge is decided by perturbing it
// by (+eps, +eps^2): that is the tie rule, the same from both sides of a face,
// at edges and at vertices, so no pixel is counted twice or missed. A face's
// depth and scalar at a pixel come from its own canonical barycentric formula,
// so the two cells sharing the face produce bitwise-equal values there and
// their segments merge exactly.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "render/int128.hpp"
#include "render/row_bands.hpp"
#include "tetvr/types.hpp"
#include "transfer/preintegrator.hpp"
#include "view/view_transform.hpp"

namespace tetvr::render {

struct FrameContext {
  const view::ViewTransform* view;
  const Node* nodes;                 // world positions (for near-plane clipping)
  const view::ProjectedNode* proj;
  const uint8_t* behind;             // node lies behind the near plane
  const transfer::PreIntegrator* pre;
};

struct ScanCounters {
  uint64_t cells = 0;      // cells visited
  uint64_t culled = 0;     // cells that cover no pixel centre
  uint64_t clipped = 0;    // cells crossing the near plane
  uint64_t segments = 0;   // segments generated
  uint64_t setups = 0;     // cells set up for rasterisation (edges, faces)
  uint64_t primary = 0;    // of those, cells whose first row lies in these rows' bands
  uint64_t skipped = 0;    // cells on the image that touch none of these rows
};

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

// `constant`: the cell's value for cell data (the scalar is then constant
// over the cell), null for point data.
void scanConvertClipped(const FrameContext& f, const uint32_t id[4], int sigma, const float* constant,
                        std::vector<RaySegment>& out);

// The segment for one pixel from the entry and exit values h, hs (see
// ProjectedNode); `piece`: the transfer function's interval that holds all of
// the cell's values, or -1 (see PreIntegrator::commonInterval).
template <class Sink>
inline void emitSegment(const FrameContext& f, int x, int y, double hF, double hsF, double hB, double hsB, int piece,
                        Sink& sink, ScanCounters& k) {
  double dF, sF, dB, sB;
  if (f.view->parallel()) {
    dF = hF, sF = hsF, dB = hB, sB = hsB;
  } else {
    dF = 1.0 / hF, sF = hsF * dF, dB = 1.0 / hB, sB = hsB * dB;
  }
  float zin = float(dF), zout = float(dB);
  if (zin == zout) return;  // no length: nothing to add, neighbours still meet
  double L = (dB - dF) * f.view->rayLengthPerDepth(x, y);
  float rgba[4];
  if (piece >= 0)
    f.pre->integrateIn(piece, sF, sB, L > 0 ? L : 0.0, rgba);
  else
    f.pre->integrate(sF, sB, L > 0 ? L : 0.0, rgba);
  ++k.segments;
  sink(uint32_t(x), uint32_t(y), zin, zout, rgba);
}

#if defined(__SSE2__)
// The segments for pixels (x, y) and (x + 1, y) from their entry and exit
// values in two lanes: the operations of emitSegment(), so the same bits.
template <class Sink>
inline void emitPair(const FrameContext& f, int x, int y, __m128d hF, __m128d hsF, __m128d hB, __m128d hsB, int piece,
                     Sink& sink, ScanCounters& k) {
  __m128d dF = hF, sF = hsF, dB = hB, sB = hsB;
  if (!f.view->parallel()) {
    const __m128d one = _mm_set1_pd(1.0);
    dF = _mm_div_pd(one, hF), sF = _mm_mul_pd(hsF, dF), dB = _mm_div_pd(one, hB), sB = _mm_mul_pd(hsB, dB);
  }
  alignas(16) float zin[4], zout[4];
  _mm_store_ps(zin, _mm_cvtpd_ps(dF));
  _mm_store_ps(zout, _mm_cvtpd_ps(dB));
  if (zin[0] == zout[0] || zin[1] == zout[1]) {  // a lane of no length: one at a time
    alignas(16) double v[4][2];
    _mm_store_pd(v[0], hF), _mm_store_pd(v[1], hsF), _mm_store_pd(v[2], hB), _mm_store_pd(v[3], hsB);
    for (int l = 0; l < 2; ++l) emitSegment(f, x + l, y, v[0][l], v[1][l], v[2][l], v[3][l], piece, sink, k);
    return;
  }
  __m128d L = _mm_mul_pd(_mm_sub_pd(dB, dF), f.view->rayLengthPerDepth2(x, y));
  L = _mm_and_pd(L, _mm_cmpgt_pd(L, _mm_setzero_pd()));  // L > 0 ? L : 0
  float c0[4], c1[4];
  if (piece >= 0)
    f.pre->integrate2In(piece, sF, sB, L, c0, c1);
  else
    f.pre->integrate2(sF, sB, L, c0, c1);
  k.segments += 2;
  sink(uint32_t(x), uint32_t(y), zin[0], zout[0], c0);
  sink(uint32_t(x + 1), uint32_t(y), zin[1], zout[1], c1);
}
#endif

#if defined(__AVX2__)
// Pixels x .. x + 3 of a span whose cell lies in interval `piece` (>= 0):
// emitPair()'s operations in four lanes, the integral with the deepest
// segment's polynomial tier; false (nothing emitted) when a segment has no
// length or needs the closed forms: then take the pairs.
template <class Sink>
inline bool emitQuad(const FrameContext& f, int x, int y, __m256d hF, __m256d hsF, __m256d hB, __m256d hsB, int piece,
                     Sink& sink, ScanCounters& k) {
  __m256d dF = hF, sF = hsF, dB = hB, sB = hsB;
  if (!f.view->parallel()) {
    const __m256d one = _mm256_set1_pd(1.0);
    dF = _mm256_div_pd(one, hF), sF = _mm256_mul_pd(hsF, dF), dB = _mm256_div_pd(one, hB), sB = _mm256_mul_pd(hsB, dB);
  }
  const __m128 zin = _mm256_cvtpd_ps(dF), zout = _mm256_cvtpd_ps(dB);
  if (_mm_movemask_ps(_mm_cmpeq_ps(zin, zout))) return false;
  const __m256d L = _mm256_mul_pd(_mm256_sub_pd(dB, dF), f.view->rayLengthPerDepth4(x, y));
  alignas(16) float c[4][4], zi[4], zo[4];
  if (!f.pre->integrate4In(piece, sF, sB, L, c)) return false;
  _mm_store_ps(zi, zin), _mm_store_ps(zo, zout);
  k.segments += 4;
  for (int l = 0; l < 4; ++l) sink(uint32_t(x + l), uint32_t(y), zi[l], zo[l], c[l]);
  return true;
}
#endif

template <class Int, class Sink>
void rasterizeTet(const FrameContext& f, const uint32_t id[4], int sigma, const float* constant, int x0, int x1, int y0,
                  int y1, const RowBands& rows, Sink& sink, ScanCounters& kc) {
  const view::ProjectedNode* P[4] = {&f.proj[id[0]], &f.proj[id[1]], &f.proj[id[2]], &f.proj[id[3]]};
  // Cell data: the same positions and depths (so faces still meet bit for
  // bit), the scalar constant: hs = c (orthographic) or c h (perspective).
  view::ProjectedNode constantNodes[4];
  if (constant) {
    for (int i = 0; i < 4; ++i) {
      constantNodes[i] = *P[i];
      constantNodes[i].hs = f.view->parallel() ? double(*constant) : double(*constant) * P[i]->h;
      P[i] = &constantNodes[i];
    }
  }
  const Int one = Int(1) << view::kFixedShift;
  Int X[4], Y[4];
  for (int i = 0; i < 4; ++i) X[i] = Int(P[i]->X), Y[i] = Int(P[i]->Y);
  Int dx[6], dy[6], Erow[6], sx[6], sy[6], tie[6];
  const Int px0 = Int(x0) * one, py0 = Int(rows.next(y0)) * one;
  for (int e = 0; e < 6; ++e) {
    int a = kEdgeA[e], b = kEdgeB[e];
    dx[e] = X[b] - X[a];
    dy[e] = Y[b] - Y[a];
    Erow[e] = dx[e] * (py0 - Y[a]) - dy[e] * (px0 - X[a]);
    sx[e] = -dy[e] * one;
    sy[e] = dx[e] * one;
    tie[e] = (dy[e] < 0 || (dy[e] == 0 && dx[e] > 0)) ? 1 : 0;
  }
  Int A[4];
  A[0] = dx[5] * (Y[1] - Y[2]) - dy[5] * (X[1] - X[2]);
  A[1] = dx[5] * (Y[0] - Y[2]) - dy[5] * (X[0] - X[2]);
  A[2] = dx[4] * (Y[0] - Y[1]) - dy[4] * (X[0] - X[1]);
  A[3] = dx[3] * (Y[0] - Y[1]) - dy[3] * (X[0] - X[1]);
  struct Face {
    unsigned mask, want;
    FacePlane plane;
  };
  Face front[3], back[3];
  int nf = 0, nb = 0;
  for (int fc = 0; fc < 4; ++fc) {
    if (A[fc] == 0) continue;  // seen edge-on: covers no pixel
    const int* fv = kFaceV[fc];
    const int* fe = kFaceE[fc];
    Face face;
    face.mask = (1u << fe[0]) | (1u << fe[1]) | (1u << fe[2]);
    face.want = A[fc] > 0 ? (1u << fe[0]) | (1u << fe[2]) : (1u << fe[1]);
    face.plane = makeFacePlane<Int>(*P[fv[0]], *P[fv[1]], *P[fv[2]]);
    bool isFront = kFaceSign[fc] * sigma * (A[fc] > 0 ? 1 : -1) > 0;
    if (isFront) {
      if (nf < 3) front[nf++] = face;
    } else if (nb < 3) {
      back[nb++] = face;
    }
  }
  if (nf == 0 || nb == 0) return;
  float smin = constant ? *constant : f.nodes[id[0]].s, smax = smin;
  if (!constant)
    for (int i = 1; i < 4; ++i) smin = std::min(smin, f.nodes[id[i]].s), smax = std::max(smax, f.nodes[id[i]].s);
  const int piece = f.pre->commonInterval(smin, smax);
  // Along a row each edge bit (E + tie > 0) flips at most once, at a
  // breakpoint found by exact integer division; between breakpoints the bits,
  // and so the front and back faces, are constant. Only the pixels inside the
  // projection are visited.
  const int n = x1 - x0 + 1;
  int bandEnd = rows.bandEnd(rows.next(y0));  // (divisions only where a band ends)
  for (int y = rows.next(y0); y <= y1; ++y) {
    if (y > bandEnd) {  // on to the next band of these rows (the edge functions step exactly)
      const int to = rows.next(y);
      if (to > y1) break;
      for (int e = 0; e < 6; ++e) Erow[e] += Int(to - y) * sy[e];
      y = to;
      bandEnd = rows.bandEnd(y);
    }
    unsigned bits = 0;
    int brk[6], flips[6], m = 0;  // the edges that flip on this row, by breakpoint
    for (int e = 0; e < 6; ++e) {
      const Int c = Erow[e] + tie[e];  // bit at x0 + k is c + k sx > 0
      const bool b0 = c > 0;
      bits |= unsigned(b0) << e;
      if (b0 == (c + Int(n - 1) * sx[e] > 0)) continue;  // no flip on this row
      brk[e] = int(sx[e] > 0 ? floorDiv<Int>(-c, sx[e]) + 1 : ceilDiv<Int>(c, -sx[e]));
      int t = m++;
      for (; t > 0 && brk[flips[t - 1]] > brk[e]; --t) flips[t] = flips[t - 1];
      flips[t] = e;
    }
    int k = 0;
    for (int t = 0; t <= m; ++t) {
      const int next = t < m ? brk[flips[t]] : n;
      if (next > k) {
        int fi = -1, bi = -1;
        for (int q = 0; q < nf; ++q)
          if ((bits & front[q].mask) == front[q].want) {
            fi = q;
            break;
          }
        if (fi >= 0)
          for (int q = 0; q < nb; ++q)
            if ((bits & back[q].mask) == back[q].want) {
              bi = q;
              break;
            }
        if (fi >= 0 && bi >= 0) {
          const FacePlane& F = front[fi].plane;
          const FacePlane& B = back[bi].plane;
          const double fh = F.rowH(y), fs = F.rowHs(y), bh = B.rowH(y), bs = B.rowHs(y);
          int x = x0 + k;
#if defined(__SSE2__)
          // Two pixels at a time.
          const __m128d vfh = _mm_set1_pd(fh), vfs = _mm_set1_pd(fs), vbh = _mm_set1_pd(bh), vbs = _mm_set1_pd(bs);
          const __m128d fgx = _mm_set1_pd(F.hgx), fsx = _mm_set1_pd(F.sgx), bgx = _mm_set1_pd(B.hgx), bsx = _mm_set1_pd(B.sgx);
#if defined(__AVX2__)
          if (piece >= 0) {  // four pixels at a time
            const __m256d wfh = _mm256_set1_pd(fh), wfs = _mm256_set1_pd(fs), wbh = _mm256_set1_pd(bh), wbs = _mm256_set1_pd(bs);
            const __m256d wfgx = _mm256_set1_pd(F.hgx), wfsx = _mm256_set1_pd(F.sgx), wbgx = _mm256_set1_pd(B.hgx),
                          wbsx = _mm256_set1_pd(B.sgx);
            for (; x + 3 < x0 + next; x += 4) {
              const __m256d rf = _mm256_set_pd(F.dx(x + 3), F.dx(x + 2), F.dx(x + 1), F.dx(x));
              const __m256d rb = _mm256_set_pd(B.dx(x + 3), B.dx(x + 2), B.dx(x + 1), B.dx(x));
              const __m256d qfh = _mm256_add_pd(wfh, _mm256_mul_pd(wfgx, rf)), qfs = _mm256_add_pd(wfs, _mm256_mul_pd(wfsx, rf));
              const __m256d qbh = _mm256_add_pd(wbh, _mm256_mul_pd(wbgx, rb)), qbs = _mm256_add_pd(wbs, _mm256_mul_pd(wbsx, rb));
              if (emitQuad(f, x, y, qfh, qfs, qbh, qbs, piece, sink, kc)) continue;
              for (int h = 0; h < 2; ++h) {  // the same values, two at a time
                auto half = [h](__m256d v) { return h ? _mm256_extractf128_pd(v, 1) : _mm256_castpd256_pd128(v); };
                emitPair(f, x + 2 * h, y, half(qfh), half(qfs), half(qbh), half(qbs), piece, sink, kc);
              }
            }
          }
#endif
          for (; x + 1 < x0 + next; x += 2) {
            const __m128d rf = _mm_set_pd(F.dx(x + 1), F.dx(x)), rb = _mm_set_pd(B.dx(x + 1), B.dx(x));
            emitPair(f, x, y, _mm_add_pd(vfh, _mm_mul_pd(fgx, rf)), _mm_add_pd(vfs, _mm_mul_pd(fsx, rf)),
                     _mm_add_pd(vbh, _mm_mul_pd(bgx, rb)), _mm_add_pd(vbs, _mm_mul_pd(bsx, rb)), piece, sink, kc);
          }
#endif
          for (; x < x0 + next; ++x) {
            const double rf = F.dx(x), rb = B.dx(x);
            emitSegment(f, x, y, fh + F.hgx * rf, fs + F.sgx * rf, bh + B.hgx * rb, bs + B.sgx * rb, piece, sink, kc);
          }
        }
        k = next;
      }
      if (t < m) bits ^= 1u << flips[t];
    }
    for (int e = 0; e < 6; ++e) Erow[e] += sy[e];
  }
}

// Where a cell lands this frame: wholly behind the near plane or on no pixel
// of the image (Culled), across the near plane (Clipped: clipped in 3D), or
// in front of it with the pixel box [x0, x1] x [y0, y1] (clamped to the
// image) that holds every pixel centre it may cover, and its fixed-point
// screen extent. The one test the scan, the threads' binning and the scale
// model share.
struct Footprint {
  enum Kind { Culled, Clipped, Box } kind = Culled;
  int64_t x0 = 0, x1 = -1, y0 = 0, y1 = -1, minX = 0, maxX = 0, minY = 0, maxY = 0;
};
inline Footprint footprint(const FrameContext& f, const uint32_t v[4]) {
  Footprint b;
  const int nbehind = f.behind[v[0]] + f.behind[v[1]] + f.behind[v[2]] + f.behind[v[3]];
  if (nbehind == 4) return b;
  if (nbehind > 0) {
    b.kind = Footprint::Clipped;
    return b;
  }
  b.minX = f.proj[v[0]].X, b.maxX = b.minX, b.minY = f.proj[v[0]].Y, b.maxY = b.minY;
  for (int i = 1; i < 4; ++i) {
    const auto& p = f.proj[v[i]];
    b.minX = std::min(b.minX, p.X), b.maxX = std::max(b.maxX, p.X);
    b.minY = std::min(b.minY, p.Y), b.maxY = std::max(b.maxY, p.Y);
  }
  const int64_t one = int64_t(1) << view::kFixedShift;
  b.x0 = std::max<int64_t>(0, ceilDiv(b.minX, one)), b.x1 = std::min<int64_t>(f.view->width() - 1, floorDiv(b.maxX, one));
  b.y0 = std::max<int64_t>(0, ceilDiv(b.minY, one)), b.y1 = std::min<int64_t>(f.view->height() - 1, floorDiv(b.maxY, one));
  if (b.x0 <= b.x1 && b.y0 <= b.y1) b.kind = Footprint::Box;
  return b;
}

// Scan-converts one cell into segments passed to sink(x, y, zin, zout, rgba),
// for the pixels of `rows` only. `constant`: the cell's value (cell data), or
// null (point data).
template <class Sink>
void scanConvertCell(const FrameContext& f, const Cell& cell, const float* constant, const RowBands& rows, Sink& sink,
                     ScanCounters& k, std::vector<RaySegment>& scratch) {
  ++k.cells;
  // Culling first (most cells of a large mesh cover no pixel centre), from
  // the nodes in any order; the ids are sorted only for cells drawn.
  const uint32_t* v = cell.v;
  const Footprint fp = footprint(f, v);
  if (fp.kind == Footprint::Culled) {
    ++k.culled;
    return;
  }
  uint32_t id[4] = {v[0], v[1], v[2], v[3]};
  if (fp.kind == Footprint::Clipped) {
    const int sigma = sortIds(id);  // cells are stored positively oriented
    // (Rare: the camera is inside the mesh. Every thread clips the cell and
    // keeps the segments on its rows.)
    ++k.clipped;
    ++k.setups;
    if (rows.index == 0) ++k.primary;
    scratch.clear();
    scanConvertClipped(f, id, sigma, constant, scratch);
    for (auto& s : scratch) {
      if (!rows.all() && !rows.owns(int(pixelY(s.pixel)))) continue;
      float rgba[4] = {s.r, s.g, s.b, s.a};
      sink(pixelX(s.pixel), pixelY(s.pixel), s.zin, s.zout, rgba);
      ++k.segments;
    }
    return;
  }
  const int x0 = int(fp.x0), x1 = int(fp.x1), y0 = int(fp.y0), y1 = int(fp.y1);
  if (rows.next(y0) > y1) {
    ++k.skipped;
    return;
  }
  ++k.setups;
  if (rows.all() || rows.owns(y0)) ++k.primary;
  const int sigma = sortIds(id);  // cells are stored positively oriented
  // int64 is exact while the cell's screen box stays below 2^13 pixels.
  constexpr int64_t lim = int64_t(1) << (13 + view::kFixedShift);
  if (fp.maxX - fp.minX <= lim && fp.maxY - fp.minY <= lim)
    rasterizeTet<int64_t>(f, id, sigma, constant, x0, x1, y0, y1, rows, sink, k);
  else
    rasterizeTet<Int128>(f, id, sigma, constant, x0, x1, y0, y1, rows, sink, k);
}

}  // namespace tetvr::render
