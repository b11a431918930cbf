// Segment colour from the transfer function: splits the segment where the
// scalar crosses a control point, so that colour and extinction are linear on
// each piece, integrates each piece exactly and composites them front to back.
#pragma once
#include <vector>

#include "tetvr/transfer.hpp"
#include "transfer/attenuation.hpp"

namespace tetvr::transfer {

class PreIntegrator {
 public:
  explicit PreIntegrator(const TransferFunction& tf);
  // Premultiplied RGBA of a segment of length L whose scalar goes linearly from
  // sf (entry) to sb (exit).
  // Inline: the common segment lies within one piece of the transfer function.
  void integrate(double sf, double sb, double L, float out[4]) const {
    const int k = cleanInterval(sf);
    if (L > 0 && k >= 0 && k == cleanInterval(sb)) return integrateIn(m_intervals[size_t(k)], sf, sb, L, out);
    integrateSplit(sf, sb, L, out);
  }
  // The interval that holds all of [smin, smax] with a margin (see
  // cleanInterval), or -1. A cell whose node values all lie in one such
  // interval has every segment in it, whatever the rounding of the values
  // interpolated at its pixels: the per-segment look-ups can be skipped.
  int commonInterval(double smin, double smax) const {
    const int k = cleanInterval(smin);
    return k >= 0 && k == cleanInterval(smax) ? k : -1;
  }
  // integrate() for a segment known to lie in interval k (commonInterval).
  void integrateIn(int k, double sf, double sb, double L, float out[4]) const {
    if (L > 0) return integrateIn(m_intervals[size_t(k)], sf, sb, L, out);
    integrateSplit(sf, sb, L, out);
  }
#if defined(__SSE2__)
  // Two segments at once (neighbouring pixels of a span), lane 0 into out0.
  // The common case, each within one clean interval and of small optical
  // depth (attenuation()'s polynomial tiers), runs in SSE2 lanes with the
  // same operations, so it gives the same bits; anything else goes through
  // integrate() per segment.
  void integrate2(__m128d sf, __m128d sb, __m128d L, float out0[4], float out1[4]) const {
    alignas(16) double f[2], b[2], l[2];
    _mm_store_pd(f, sf), _mm_store_pd(b, sb), _mm_store_pd(l, L);
    const int k0 = cleanInterval(f[0]), k1 = cleanInterval(f[1]);
    if (l[0] > 0 && l[1] > 0 && k0 >= 0 && k1 >= 0 && k0 == cleanInterval(b[0]) && k1 == cleanInterval(b[1]) &&
        inLanes(pair(m_intervals[size_t(k0)], m_intervals[size_t(k1)]), sf, sb, L, out0, out1))
      return;
    integrate(f[0], b[0], l[0], out0);
    integrate(f[1], b[1], l[1], out1);
  }
  // integrate2() for two segments known to lie in interval k (commonInterval).
  void integrate2In(int k, __m128d sf, __m128d sb, __m128d L, float out0[4], float out1[4]) const {
    if (_mm_movemask_pd(_mm_cmpgt_pd(L, _mm_setzero_pd())) == 3 && inLanes(m_lanes2[size_t(k)], sf, sb, L, out0, out1))
      return;
    alignas(16) double f[2], b[2], l[2];
    _mm_store_pd(f, sf), _mm_store_pd(b, sb), _mm_store_pd(l, L);
    integrate(f[0], b[0], l[0], out0);
    integrate(f[1], b[1], l[1], out1);
  }
#endif
#if defined(__AVX2__)
  // Four segments known to lie in interval k (commonInterval), as
  // integrateIn() in four lanes, out[l] from lane l (the polynomial tier of
  // the deepest); false (nothing written) if one has no length or needs the
  // closed forms.
  bool integrate4In(int k, __m256d sf, __m256d sb, __m256d L, float out[4][4]) const {
    if (_mm256_movemask_pd(_mm256_cmp_pd(L, _mm256_setzero_pd(), _CMP_GT_OQ)) != 15) return false;
    detail::Lanes4 rgba[4] = {detail::Lanes4(0.0), detail::Lanes4(0.0), detail::Lanes4(0.0), detail::Lanes4(0.0)};
    if (!shade(m_lanes4[size_t(k)], sf, sb, L, rgba)) return false;
    __m128 r = _mm256_cvtpd_ps(rgba[0].v), g = _mm256_cvtpd_ps(rgba[1].v);
    __m128 b = _mm256_cvtpd_ps(rgba[2].v), a = _mm256_cvtpd_ps(rgba[3].v);
    _MM_TRANSPOSE4_PS(r, g, b, a);  // now one segment's rgba each
    _mm_storeu_ps(out[0], r), _mm_storeu_ps(out[1], g), _mm_storeu_ps(out[2], b), _mm_storeu_ps(out[3], a);
    return true;
  }
#endif

 private:
  struct Interval {  // c(s) = c + dc (s - s0), tau(s) = t + dt (s - s0)
    double s0, c[3], dc[3], t, dt;
  };
  void integrateIn(const Interval& iv, double sf, double sb, double L, float out[4]) const {
    const double dF = sf - iv.s0, dB = sb - iv.s0;
    const Attenuation at = attenuation((iv.t + iv.dt * dF) * L, (iv.t + iv.dt * dB) * L);
    // c(sf) P + c(sb) Q with c(s) = c + dc (s - s0).
    const double w0 = at.P + at.Q, w1 = dF * at.P + dB * at.Q;
    for (int c = 0; c < 3; ++c) out[c] = float(iv.c[c] * w0 + iv.dc[c] * w1);
    out[3] = float(at.A);
  }
#if defined(__SSE2__)
  // An interval's coefficients in W lanes: one interval in all, or (pair) a
  // different one per lane.
  template <int W>
  struct Lanes {
    detail::LanesOf<W> s0, t, dt, c[3], dc[3];
  };
  template <int W>
  static Lanes<W> broadcast(const Interval& i) {
    using L = detail::LanesOf<W>;
    return {L(i.s0), L(i.t), L(i.dt), {L(i.c[0]), L(i.c[1]), L(i.c[2])}, {L(i.dc[0]), L(i.dc[1]), L(i.dc[2])}};
  }
  static Lanes<2> pair(const Interval& i0, const Interval& i1) {
    auto two = [](double lane0, double lane1) { return detail::Lanes(_mm_set_pd(lane1, lane0)); };
    return {two(i0.s0, i1.s0), two(i0.t, i1.t), two(i0.dt, i1.dt), {two(i0.c[0], i1.c[0]), two(i0.c[1], i1.c[1]), two(i0.c[2], i1.c[2])},
            {two(i0.dc[0], i1.dc[0]), two(i0.dc[1], i1.dc[1]), two(i0.dc[2], i1.dc[2])}};
  }
  // integrateIn() lane by lane, in double: rgba (premultiplied) of W
  // segments of positive length; false if a lane needs the closed forms.
  template <int W>
  static bool shade(const Lanes<W>& p, typename detail::Simd<W>::V sf, typename detail::Simd<W>::V sb,
                    typename detail::Simd<W>::V L, detail::LanesOf<W> rgba[4]) {
    using T = detail::LanesOf<W>;
    const T len(L), dF = T(sf) - p.s0, dB = T(sb) - p.s0;
    const T a = (p.t + p.dt * dF) * len, b = (p.t + p.dt * dB) * len;
    T P(0.0), Q(0.0), A(0.0);
    bool ok = false;
    if constexpr (W == 2) ok = attenuation2(a, b, P, Q, A);
#if defined(__AVX2__)
    if constexpr (W == 4) ok = attenuation4(a, b, P, Q, A);
#endif
    if (!ok) return false;
    // c(sf) P + c(sb) Q with c(s) = c + dc (s - s0).
    const T w0 = P + Q, w1 = dF * P + dB * Q;
    for (int k = 0; k < 3; ++k) rgba[k] = p.c[k] * w0 + p.dc[k] * w1;
    rgba[3] = A;
    return true;
  }
  // Two segments (shade) into out0 and out1.
  static bool inLanes(const Lanes<2>& p, __m128d sf, __m128d sb, __m128d L, float out0[4], float out1[4]) {
    detail::Lanes rgba[4] = {detail::Lanes(0.0), detail::Lanes(0.0), detail::Lanes(0.0), detail::Lanes(0.0)};
    if (!shade(p, sf, sb, L, rgba)) return false;
    const __m128 r = _mm_cvtpd_ps(rgba[0].v), g = _mm_cvtpd_ps(rgba[1].v);
    const __m128 b = _mm_cvtpd_ps(rgba[2].v), a = _mm_cvtpd_ps(rgba[3].v);
    const __m128 rg = _mm_unpacklo_ps(r, g), ba = _mm_unpacklo_ps(b, a);  // r0 g0 r1 g1, b0 a0 b1 a1
    _mm_storeu_ps(out0, _mm_movelh_ps(rg, ba));
    _mm_storeu_ps(out1, _mm_movehl_ps(ba, rg));
    return true;
  }
  std::vector<Lanes<2>> m_lanes2;  // each interval in two lanes (integrate2In)
#endif
#if defined(__AVX2__)
  std::vector<Lanes<4>> m_lanes4;  // and in four (integrate4In)
#endif
  static constexpr int kBins = 1024;
  // Any segment: split at every control point it crosses.
  void integrateSplit(double sf, double sb, double L, float out[4]) const;
  // s's interval when s falls in a bin that is, with its neighbours, free of
  // control points (so rounding of the bin index cannot matter); else -1.
  int cleanInterval(double s) const {
    const double f = (s - m_lo) * m_invWidth;
    return f >= 0 && f < double(kBins) ? m_clean[size_t(f)] : -1;
  }
  // The number of control points <= s (the index of s's interval).
  int intervalOf(double s) const {
    const int n = int(m_breaks.size());
    if (!(s >= m_lo)) return 0;
    double f = (s - m_lo) * m_invWidth;
    int k = f < double(m_bins.size() - 1) ? m_bins[size_t(f)] : n - 1;
    while (k > 0 && m_breaks[size_t(k - 1)] > s) --k;  // guards rounding of the bin start
    while (k < n && m_breaks[size_t(k)] <= s) ++k;
    return k;
  }
  std::vector<double> m_breaks;       // sorted control-point positions
  std::vector<Interval> m_intervals;  // m_breaks.size() + 1 (clamped ends)
  std::vector<int> m_bins;            // interval index at the start of each uniform bin
  std::vector<int> m_clean;           // see cleanInterval
  double m_lo = 0, m_invWidth = 0;
};

}  // namespace tetvr::transfer
