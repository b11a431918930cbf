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

#include "render/cell_setup.hpp"
#include "render/row_bands.hpp"
#include "render/span_emit.hpp"
#include "render/span_kernel.hpp"
#include "tetvr/types.hpp"
#include "view/view_transform.hpp"

namespace tetvr::render {

struct FrameContext {
  const view::ViewTransform* view;
  const Node* nodes;                 // world positions (for near-plane clipping)
  const view::ProjectedNode* proj;
  const uint8_t* behind;             // node lies behind the near plane
  const transfer::PreIntegrator* pre;
  SpanKernel span;          // the span kernel of this renderer's instruction set
  const SpanContext* spans;  // what every span of the frame shares
};

// What every span of a frame shares, from its view and TF.
// `geom`: the frame's surfaces, or null.
inline SpanContext spanContext(const view::ViewTransform& v, const transfer::PreIntegrator& pre,
                               const PixelGeometry* geom = nullptr) {
  SpanContext c;
  c.parallel = v.parallel(), c.cu = v.centreU(), c.invK = v.invScale(), c.pre = &pre, c.tables = pre.tables();
  c.geom = geom && geom->active() ? geom : nullptr;
  return c;
}

struct ScanCounters {
  uint64_t cells = 0;      // cells visited
  uint64_t culled = 0;     // cells that cover no pixel centre
  uint64_t clipped = 0;    // cells crossing the near plane
  uint64_t segments = 0;   // segments generated
  uint64_t setups = 0;     // cells set up for rasterisation (edges, faces)
  uint64_t primary = 0;    // of those, cells whose first row lies in these rows' bands
  uint64_t skipped = 0;    // cells on the image that touch none of these rows
  uint64_t nativeCells = 0, nativeSegments = 0;  // of the above, hexahedra, voxels, wedges and pyramids
  uint64_t behindSurface = 0;       // segments dropped wholly behind their pixel's opaque surface
  uint64_t cellsBehindSurface = 0;  // cells dropped wholly behind the opaque surfaces of their pixels
};

// `constant`: the cell's value for cell data (the scalar is then constant
// over the cell), null for point data.
void scanConvertClipped(const FrameContext& f, const uint32_t id[4], int sigma, const float* constant,
                        std::vector<RaySegment>& out);

// Pixel x of row y whose segment between faces q a surface cuts or splits
// (SpanSegments::special): its entry and exit as the span kernel computes
// them (the same expressions, so its depths meet its neighbours' bit for
// bit), the ray stopped at the opaque surface, and the part in front split
// at every fragment strictly inside it; each piece is integrated exactly, as
// any segment (the scalar is linear in depth along the ray), and goes to the
// sink front to back. Fragments at a face need no split: the merge orders
// them by depth (render/frame.cpp inserts them first).
template <class Sink>
void emitSurfacePixel(const FrameContext& f, const SpanFaces& q, double rayB2, int piece, int x, Sink& sink,
                      ScanCounters& counters) {
  const SpanContext& c = *f.spans;
  const PixelGeometry& g = *c.geom;
  const PixelSpan ps = pixelSpan(c, q, rayB2, x);
  const double dF = ps.dF, sF = ps.sF, dB = ps.dB, sB = ps.sB, ray = ps.ray;
  const size_t p = size_t(q.y) * size_t(g.width) + size_t(x);
  auto sAt = [&](double d) { return sF + (sB - sF) * ((d - dF) / (dB - dF)); };
  double end = dB, sEnd = sB;
  if (g.cuts && dB > g.cut[p]) {
    if (dF >= g.cut[p]) {
      ++counters.behindSurface;
      return;
    }
    end = g.cut[p], sEnd = sAt(end);
  }
  const float zEnd = float(end);
  auto emit = [&](double d0, double s0, float z0, double d1, double s1, float z1) {
    const double L = (d1 - d0) * ray;
    float rgba[4];
    if (piece >= 0) c.pre->integrateInAny(piece, s0, s1, L > 0 ? L : 0.0, rgba);
    else c.pre->integrateAny(s0, s1, L > 0 ? L : 0.0, rgba);
    if constexpr (requires { sink.probe(0u, 0u, 0.0f, 0.0f, rgba, 0.0, 0.0, 0.0, 0.0, 0.0, 0); })
      sink.probe(uint32_t(x), uint32_t(q.y), z0, z1, rgba, d0, d1, s0, s1, ray, piece);  // depth out's second pass
    else
      sink(uint32_t(x), uint32_t(q.y), z0, z1, rgba);
    ++counters.segments;
  };
  double d0 = dF, s0 = sF;
  float z0 = float(dF);
  if (!g.fragBegin.empty())
    for (uint32_t k = g.fragBegin[p]; k < g.fragBegin[p + 1]; ++k) {
      const float z = g.fragZ[k];
      if (!(z > z0 && z < zEnd)) continue;  // at a face, or outside: no split
      const double d = g.fragDepth[k], s = sAt(d);
      emit(d0, s0, z0, d, s, z);
      d0 = d, s0 = s, z0 = z;
    }
  if (z0 < zEnd) emit(d0, s0, z0, end, sEnd, zEnd);
}

// The segments of pixels [xa, xb) of row y between faces F and B, through
// the span kernel, to sink(x, y, zin, zout, rgba).
template <class Sink>
inline void emitSpan(const FrameContext& f, const FacePlane& F, const FacePlane& B, int y, int xa, int xb, int piece,
                     Sink& sink, ScanCounters& counters) {
  const SpanFaces q{F.rowH(y), F.rowHs(y), F.hgx, F.sgx, F.X0, B.rowH(y), B.rowHs(y), B.hgx, B.sgx, B.X0, y};
  const double b = f.view->rayB(double(y)), rayB2 = b * b;
  SpanSegments out;
  for (int x = xa; x < xb; x += SpanSegments::kMax) {
    f.span(*f.spans, q, rayB2, piece, x, std::min(xb, x + SpanSegments::kMax), out);
    for (int i = 0; i < out.n; ++i) sink(uint32_t(out.x[i]), uint32_t(y), out.zin[i], out.zout[i], out.rgba[i]);
    counters.segments += uint64_t(out.n);
    if (f.spans->geom) {
      counters.behindSurface += uint64_t(out.culled);
      for (int i = 0; i < out.nSpecial; ++i) emitSurfacePixel(f, q, rayB2, piece, out.special[i], sink, counters);
    }
  }
}

// One pixel's segment from its entry and exit values (a span of one pixel
// whose faces are constant: the same kernel, so the same bits).
template <class Sink>
inline void emitPixelValues(const FrameContext& f, int x, int y, double hF, double hsF, double hB, double hsB,
                            int piece, Sink& sink, ScanCounters& counters) {
  const int64_t X = int64_t(x) * (int64_t(1) << view::kFixedShift);
  const SpanFaces q{hF, hsF, 0.0, 0.0, X, hB, hsB, 0.0, 0.0, X, y};
  const double b = f.view->rayB(double(y));
  SpanSegments out;
  f.span(*f.spans, q, b * b, piece, x, x + 1, out);
  for (int i = 0; i < out.n; ++i) sink(uint32_t(out.x[i]), uint32_t(y), out.zin[i], out.zout[i], out.rgba[i]);
  counters.segments += uint64_t(out.n);
  if (f.spans->geom) {
    counters.behindSurface += uint64_t(out.culled);
    for (int i = 0; i < out.nSpecial; ++i) emitSurfacePixel(f, q, b * b, piece, out.special[i], sink, counters);
  }
}

template <class Int, class Sink>
void rasterizeTet(const FrameContext& f, const uint32_t id[4], int sigma, const float* constant, int x0, int x1, int y0,
                  int y1, const RowBands& rows, Sink& sink, ScanCounters& counters) {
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
        if (fi >= 0 && bi >= 0) emitSpan(f, front[fi].plane, back[bi].plane, y, x0 + k, x0 + next, piece, sink, counters);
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

// True if the cell of nodes v[0 .. n) lies wholly behind the opaque surfaces
// of its pixel box [x0, x1] x [y0, y1]: its nearest node is farther than the
// farthest cut of the box's tiles (with a margin far above the rounding of
// the depths interpolated at its pixels, so no segment it would make could
// lie in front). The cell covers those pixels with nodes' convex
// combinations, native cells too.
inline bool behindSurfaces(const FrameContext& f, const uint32_t* v, int n, int x0, int x1, int y0, int y1) {
  const PixelGeometry* g = f.spans->geom;
  if (!g || !g->cuts) return false;
  double h = f.proj[v[0]].h;
  const bool parallel = f.view->parallel();
  for (int i = 1; i < n; ++i) h = parallel ? std::min(h, f.proj[v[i]].h) : std::max(h, f.proj[v[i]].h);
  const double nearest = parallel ? h : 1.0 / h;
  const double far = g->farthestCut(x0, x1, y0, y1);
  if (std::isinf(far)) return far < 0;
  return nearest > far + 1e-9 * std::fabs(far) + 1e-300;
}

// Scan-converts one cell into segments passed to sink(x, y, zin, zout, rgba),
// for the pixels of `rows` only. `constant`: the cell's value (cell data), or
// null (point data).
template <class Sink>
void scanConvertCell(const FrameContext& f, const Cell& cell, const float* constant, const RowBands& rows, Sink& sink,
                     ScanCounters& counters, std::vector<RaySegment>& scratch) {
  ++counters.cells;
  // Culling first (most cells of a large mesh cover no pixel centre), from
  // the nodes in any order; the ids are sorted only for cells drawn.
  const uint32_t* v = cell.v;
  const Footprint fp = footprint(f, v);
  if (fp.kind == Footprint::Culled) {
    ++counters.culled;
    return;
  }
  uint32_t id[4] = {v[0], v[1], v[2], v[3]};
  if (fp.kind == Footprint::Clipped) {
    const int sigma = sortIds(id);  // cells are stored positively oriented
    // (Rare: the camera is inside the mesh. Every thread clips the cell and
    // keeps the segments on its rows.)
    ++counters.clipped;
    ++counters.setups;
    if (rows.index == 0) ++counters.primary;
    scratch.clear();
    scanConvertClipped(f, id, sigma, constant, scratch);
    for (auto& s : scratch) {
      if (!rows.all() && !rows.owns(int(pixelY(s.pixel)))) continue;
      float rgba[4] = {s.r, s.g, s.b, s.a};
      sink(pixelX(s.pixel), pixelY(s.pixel), s.zin, s.zout, rgba);
      ++counters.segments;
    }
    return;
  }
  const int x0 = int(fp.x0), x1 = int(fp.x1), y0 = int(fp.y0), y1 = int(fp.y1);
  if (rows.next(y0) > y1) {
    ++counters.skipped;
    return;
  }
  if (behindSurfaces(f, v, 4, x0, x1, y0, y1)) {
    ++counters.cellsBehindSurface;
    return;
  }
  ++counters.setups;
  if (rows.all() || rows.owns(y0)) ++counters.primary;
  const int sigma = sortIds(id);  // cells are stored positively oriented
  // int64 is exact while the cell's screen box stays below 2^13 pixels.
  constexpr int64_t lim = int64_t(1) << (13 + view::kFixedShift);
  if (fp.maxX - fp.minX <= lim && fp.maxY - fp.minY <= lim)
    rasterizeTet<int64_t>(f, id, sigma, constant, x0, x1, y0, y1, rows, sink, counters);
  else
    rasterizeTet<Int128>(f, id, sigma, constant, x0, x1, y0, y1, rows, sink, counters);
}

}  // namespace tetvr::render
