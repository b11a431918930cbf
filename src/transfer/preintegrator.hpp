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
    using detail::Lanes;
    alignas(16) double f[2], b[2], l[2];
    _mm_store_pd(f, sf), _mm_store_pd(b, sb), _mm_store_pd(l, L);
    const int k0 = cleanInterval(f[0]), k1 = cleanInterval(f[1]);
    if (l[0] > 0 && l[1] > 0 && k0 >= 0 && k1 >= 0 && k0 == cleanInterval(b[0]) && k1 == cleanInterval(b[1])) {
      const Interval &i0 = m_intervals[size_t(k0)], &i1 = m_intervals[size_t(k1)];
      auto pair = [](double lane0, double lane1) { return Lanes(_mm_set_pd(lane1, lane0)); };
      const Lanes t = pair(i0.t, i1.t), dt = pair(i0.dt, i1.dt), len(L);
      const Lanes dF = Lanes(sf) - pair(i0.s0, i1.s0), dB = Lanes(sb) - pair(i0.s0, i1.s0);
      Lanes P(0.0), Q(0.0), A(0.0);
      if (attenuation2((t + dt * dF) * len, (t + dt * dB) * len, P, Q, A)) {
        // As integrate(): c(sf) P + c(sb) Q with c(s) = c + dc (s - s0).
        const Lanes w0 = P + Q, w1 = dF * P + dB * Q;
        alignas(16) double o[4][2];
        for (int k = 0; k < 3; ++k) _mm_store_pd(o[k], (pair(i0.c[k], i1.c[k]) * w0 + pair(i0.dc[k], i1.dc[k]) * w1).v);
        _mm_store_pd(o[3], A.v);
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
