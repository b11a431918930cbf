// Segment emission, written once over simd::Pack<W>: W neighbouring pixels
// of a span at a time, with exactly the operations of one pixel, so every
// width (and so every instruction set) gives the same bits. Included only by
// span_kernel.cpp, once per instruction set (the inline namespace keeps the
// builds apart).
#pragma once
#include <cstddef>

#include "render/span_kernel.hpp"
#include "simd/pack.hpp"
#include "transfer/attenuation.hpp"
#include "view/view_transform.hpp"

namespace tetvr::render {
inline namespace TETVR_ISA_NS {

using simd::Pack;
using Tables = transfer::PreIntegrator::Tables;

// PreIntegrator::cleanInterval from its tables.
inline int cleanInterval(const Tables& t, double s) {
  const double f = (s - t.lo) * t.invWidth;
  return f >= 0 && f < double(t.bins) ? t.clean[size_t(f)] : -1;
}

inline double faceDx(int x, int64_t X0) { return double(int64_t(x) * (int64_t(1) << view::kFixedShift) - X0); }

// The W segments of pixels x .. x + W - 1 when each is regular: some length,
// a TF interval that holds it (`piece`, or each lane's clean interval) and
// an optical depth within the polynomial tiers. False (nothing written)
// otherwise: then take the pixels one at a time (emitPixel).
template <int W>
inline bool emitLanes(const SpanContext& c, const SpanFaces& q, double rayB2, int piece, int x, SpanSegments& out) {
  using T = Pack<W>;
  constexpr unsigned all = (1u << W) - 1;
  double rf[W], rb[W];
  for (int l = 0; l < W; ++l) rf[l] = faceDx(x + l, q.fX0), rb[l] = faceDx(x + l, q.bX0);
  const T RF = T::load(rf), RB = T::load(rb);
  const T hF = T(q.fh) + T(q.fgx) * RF, hsF = T(q.fs) + T(q.fsx) * RF;
  const T hB = T(q.bh) + T(q.bgx) * RB, hsB = T(q.bs) + T(q.bsx) * RB;
  T dF = hF, sF = hsF, dB = hB, sB = hsB;  // depth and scalar at entry and exit
  T ray(1.0);                                // world length per unit of depth
  if (!c.parallel) {
    dF = T(1.0) / hF, sF = hsF * dF, dB = T(1.0) / hB, sB = hsB * dB;
    const T a = (T::iota(double(x)) - T(c.cu)) * T(c.invK);
    ray = sqrt((T(1.0) + a * a) + T(rayB2));
  }
  float zin[W], zout[W];
  dF.storeFloat(zin), dB.storeFloat(zout);
  for (int l = 0; l < W; ++l)
    if (zin[l] == zout[l]) return false;  // no length: no segment there
  const T L = (dB - dF) * ray;
  if ((L > T(0.0)).bits() != all) return false;
  if (c.geom) {  // a surface cuts or splits one of these pixels: one at a time
    double b[W];
    dB.store(b);
    const size_t row = size_t(q.y) * size_t(c.geom->width) + size_t(x);
    for (int l = 0; l < W; ++l)
      if (!c.geom->plain(row + size_t(l), b[l])) return false;
  }
  // The interval's coefficients: one for all lanes, or each lane's own.
  const transfer::PreIntegrator::Interval* iv[W];
  if (piece >= 0) {
    for (int l = 0; l < W; ++l) iv[l] = &c.tables.intervals[size_t(piece)];
  } else {
    double f[W], b[W];
    sF.store(f), sB.store(b);
    for (int l = 0; l < W; ++l) {
      const int k = cleanInterval(c.tables, f[l]);
      if (k < 0 || k != cleanInterval(c.tables, b[l])) return false;
      iv[l] = &c.tables.intervals[size_t(k)];
    }
  }
  auto coef = [&](auto field) {  // one interval (the common case): a broadcast, no gather
    if (piece >= 0) return T(field(*iv[0]));
    double v[W];
    for (int l = 0; l < W; ++l) v[l] = field(*iv[l]);
    return T::load(v);
  };
  using I = transfer::PreIntegrator::Interval;
  const T s0 = coef([](const I& i) { return i.s0; });
  const T t = coef([](const I& i) { return i.t; }), dt = coef([](const I& i) { return i.dt; });
  const T dsF = sF - s0, dsB = sB - s0;
  T P(0.0), Q(0.0), A(0.0);
  if (!transfer::attenuationLanes<W>((t + dt * dsF) * L, (t + dt * dsB) * L, P, Q, A)) return false;
  // c(sf) P + c(sb) Q with c(s) = c + dc (s - s0).
  const T w0 = P + Q, w1 = dsF * P + dsB * Q;
  float rgba[4][W];
  for (int k = 0; k < 3; ++k) {
    const T ck = coef([k](const I& i) { return i.c[k]; }), dck = coef([k](const I& i) { return i.dc[k]; });
    (ck * w0 + dck * w1).storeFloat(rgba[k]);
  }
  A.storeFloat(rgba[3]);
  for (int l = 0; l < W; ++l) {
    const int n = out.n++;
    out.x[n] = x + l, out.zin[n] = zin[l], out.zout[n] = zout[l];
    for (int k = 0; k < 4; ++k) out.rgba[n][k] = rgba[k][l];
  }
  return true;
}

// One pixel: emitLanes<1>, or the general integral (the TF split at its
// control points, or the closed forms for thick segments) with the same
// values.
// Pixel x's depths and scalars at the front and back faces, and its ray's
// length per unit depth: emitLanes' operations for one lane.
struct PixelSpan {
  double dF, sF, dB, sB, ray;
};
inline PixelSpan pixelSpan(const SpanContext& c, const SpanFaces& q, double rayB2, int x) {
  const double rf = faceDx(x, q.fX0), rb = faceDx(x, q.bX0);
  const double hF = q.fh + q.fgx * rf, hsF = q.fs + q.fsx * rf, hB = q.bh + q.bgx * rb, hsB = q.bs + q.bsx * rb;
  PixelSpan s{hF, hsF, hB, hsB, 1.0};
  if (!c.parallel) {
    s.dF = 1.0 / hF, s.sF = hsF * s.dF, s.dB = 1.0 / hB, s.sB = hsB * s.dB;
    const double a = (double(x) - c.cu) * c.invK;
    s.ray = __builtin_sqrt((1.0 + a * a) + rayB2);
  }
  return s;
}

inline void emitPixel(const SpanContext& c, const SpanFaces& q, double rayB2, int piece, int x, SpanSegments& out) {
  if (emitLanes<1>(c, q, rayB2, piece, x, out)) return;
  const PixelSpan ps = pixelSpan(c, q, rayB2, x);
  double dF = ps.dF, sF = ps.sF, dB = ps.dB, sB = ps.sB;
  const double ray = ps.ray;
  const float zin = float(dF), zout = float(dB);
  if (zin == zout) return;
  if (c.geom) {
    const size_t p = size_t(q.y) * size_t(c.geom->width) + size_t(x);
    if (!c.geom->plain(p, dB)) {
      if (c.geom->cuts && dF >= c.geom->cut[p]) ++out.culled;  // wholly behind: never integrated
      else out.special[out.nSpecial++] = x;                     // cut or split: scan_converter.hpp
      return;
    }
  }
  const double L = (dB - dF) * ray;
  const int n = out.n;
  if (piece >= 0)
    c.pre->integrateInAny(piece, sF, sB, L > 0 ? L : 0.0, out.rgba[n]);
  else
    c.pre->integrateAny(sF, sB, L > 0 ? L : 0.0, out.rgba[n]);
  out.x[n] = x, out.zin[n] = zin, out.zout[n] = zout;
  ++out.n;
}

// Pixels [x, xEnd): W at a time, the rest at narrower widths.
template <int W>
inline void emitRun(const SpanContext& c, const SpanFaces& q, double rayB2, int piece, int& x, int xEnd,
                    SpanSegments& out) {
  if constexpr (W > 1) {
    for (; x + W <= xEnd; x += W)
      if (!emitLanes<W>(c, q, rayB2, piece, x, out))
        for (int l = 0; l < W; ++l) emitPixel(c, q, rayB2, piece, x + l, out);
  }
  if constexpr (W > 2) emitRun<W / 2>(c, q, rayB2, piece, x, xEnd, out);
  for (; x < xEnd; ++x) emitPixel(c, q, rayB2, piece, x, out);
}

template <int W>
inline void emitSpan(const SpanContext& c, const SpanFaces& q, double rayB2, int piece, int x, int xEnd,
                     SpanSegments& out) {
  out.n = 0, out.culled = 0, out.nSpecial = 0;
  emitRun<W>(c, q, rayB2, piece, x, xEnd, out);  // (W = 1: pixel by pixel)
}

}  // namespace TETVR_ISA_NS
}  // namespace tetvr::render
