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
    if (L > 0 && k >= 0 && k == cleanInterval(sb)) {
      const Interval& iv = m_intervals[size_t(k)];
      const double dF = sf - iv.s0, dB = sb - iv.s0;
      const Attenuation at = attenuation((iv.t + iv.dt * dF) * L, (iv.t + iv.dt * dB) * L);
      // c(sf) P + c(sb) Q with c(s) = c + dc (s - s0).
      const double w0 = at.P + at.Q, w1 = dF * at.P + dB * at.Q;
      for (int c = 0; c < 3; ++c) out[c] = float(iv.c[c] * w0 + iv.dc[c] * w1);
      out[3] = float(at.A);
      return;
    }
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
    if (l[0] > 0 && l[1] > 0 && k0 >= 0 && k1 >= 0 && k0 == cleanInterval(b[0]) && k1 == cleanInterval(b[1])) {
      const Interval &i0 = m_intervals[size_t(k0)], &i1 = m_intervals[size_t(k1)];
      const __m128d s0 = _mm_set_pd(i1.s0, i0.s0), t = _mm_set_pd(i1.t, i0.t), dt = _mm_set_pd(i1.dt, i0.dt);
      const __m128d dF = _mm_sub_pd(sf, s0), dB = _mm_sub_pd(sb, s0), zero = _mm_setzero_pd();
      __m128d a = _mm_mul_pd(_mm_add_pd(t, _mm_mul_pd(dt, dF)), L);
      __m128d c = _mm_mul_pd(_mm_add_pd(t, _mm_mul_pd(dt, dB)), L);
      // attenuation(): negative depths (rounding) count as zero.
      a = _mm_and_pd(a, _mm_cmpge_pd(a, zero)), c = _mm_and_pd(c, _mm_cmpge_pd(c, zero));
      const __m128d mx = _mm_max_pd(a, c);
      const int tier1 = _mm_movemask_pd(_mm_cmple_pd(mx, _mm_set1_pd(kThinDepth)));
      const int tier2 = _mm_movemask_pd(_mm_cmple_pd(mx, _mm_set1_pd(kSmallDepth)));
      const int tier3 = _mm_movemask_pd(_mm_cmple_pd(mx, _mm_set1_pd(kMidDepth)));
      if (tier3 == 3) {
        // Each lane with its own tier of attenuation()'s polynomials.
        const __m128d m = _mm_mul_pd(_mm_set1_pd(0.5), _mm_add_pd(a, c));
        auto tierOf = [&](int lane) { return (tier1 >> lane & 1) ? 1 : (tier2 >> lane & 1) ? 2 : 3; };
        auto poly = [&](int tier, __m128d& P, __m128d& A) {
          if (tier == 1) P = detail::smallP4(a, c), A = detail::smallA6(m);
          else if (tier == 2) P = detail::smallP<6>(a, c), A = detail::smallA<8>(m);
          else P = detail::smallP<8>(a, c), A = detail::smallA<10>(m);
        };
        const int t0 = tierOf(0), t1 = tierOf(1);
        __m128d P, A;
        poly(t0, P, A);
        if (t1 != t0) {  // lane 1 from its own tier
          __m128d P1, A1;
          poly(t1, P1, A1);
          const __m128d hi = _mm_castsi128_pd(_mm_set_epi64x(-1, 0));
          P = _mm_or_pd(_mm_and_pd(hi, P1), _mm_andnot_pd(hi, P));
          A = _mm_or_pd(_mm_and_pd(hi, A1), _mm_andnot_pd(hi, A));
        }
        const __m128d Q = _mm_sub_pd(A, P);
        const __m128d w0 = _mm_add_pd(P, Q), w1 = _mm_add_pd(_mm_mul_pd(dF, P), _mm_mul_pd(dB, Q));
        alignas(16) double o[4][2];
        for (int k = 0; k < 3; ++k)
          _mm_store_pd(o[k], _mm_add_pd(_mm_mul_pd(_mm_set_pd(i1.c[k], i0.c[k]), w0),
                                        _mm_mul_pd(_mm_set_pd(i1.dc[k], i0.dc[k]), w1)));
        _mm_store_pd(o[3], A);
        for (int k = 0; k < 4; ++k) out0[k] = float(o[k][0]), out1[k] = float(o[k][1]);
        return;
      }
    }
    integrate(f[0], b[0], l[0], out0);
    integrate(f[1], b[1], l[1], out1);
  }
#endif

 private:
  struct Interval {  // c(s) = c + dc (s - s0), tau(s) = t + dt (s - s0)
    double s0, c[3], dc[3], t, dt;
  };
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
