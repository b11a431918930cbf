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
  // integrate() and integrateIn(), out of line: the span kernels' general
  // case (each instruction set's kernel calls the one baseline build).
  void integrateAny(double sf, double sb, double L, float out[4]) const;
  void integrateInAny(int k, double sf, double sb, double L, float out[4]) const;

  struct Interval {  // c(s) = c + dc (s - s0), tau(s) = t + dt (s - s0)
    double s0, c[3], dc[3], t, dt;
  };
  // What the span kernels read to integrate in lanes (span_emit.hpp).
  struct Tables {
    const Interval* intervals = nullptr;
    const int* clean = nullptr;  // see cleanInterval
    double lo = 0, invWidth = 0;
    int bins = 0;
  };
  Tables tables() const { return {m_intervals.data(), m_clean.data(), m_lo, m_invWidth, kBins}; }

  // For the native cells' integral (render/native_integral.cpp): the sorted
  // control points, the interval k (between control points k - 1 and k; the
  // first and last clamped) and the one holding s.
  const std::vector<double>& breaks() const { return m_breaks; }
  const Interval& interval(int k) const { return m_intervals[size_t(k)]; }
  int intervalIndex(double s) const { return intervalOf(s); }
  // Over the whole TF: the largest extinction and colour component and the
  // largest magnitudes of their slopes (per unit of the scalar).
  struct Extremes {
    double tau = 0, dtau = 0, c = 0, dc = 0;
  };
  const Extremes& extremes() const { return m_extremes; }

 private:
  void integrateIn(const Interval& iv, double sf, double sb, double L, float out[4]) const {
    const double dF = sf - iv.s0, dB = sb - iv.s0;
    const Attenuation at = attenuation((iv.t + iv.dt * dF) * L, (iv.t + iv.dt * dB) * L);
    // c(sf) P + c(sb) Q with c(s) = c + dc (s - s0).
    const double w0 = at.P + at.Q, w1 = dF * at.P + dB * at.Q;
    for (int c = 0; c < 3; ++c) out[c] = float(iv.c[c] * w0 + iv.dc[c] * w1);
    out[3] = float(at.A);
  }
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
  Extremes m_extremes;
};

}  // namespace tetvr::transfer
