// Segment colour from the transfer function: splits the segment where the
// scalar crosses a control point, so that colour and extinction are linear on
// each piece, integrates each piece exactly and composites them front to back.
#pragma once
#include <vector>

#include "tetvr/transfer.hpp"

namespace tetvr::transfer {

class PreIntegrator {
 public:
  explicit PreIntegrator(const TransferFunction& tf);
  // Premultiplied RGBA of a segment of length L whose scalar goes linearly from
  // sf (entry) to sb (exit).
  void integrate(double sf, double sb, double L, float out[4]) const;

 private:
  struct Interval {  // c(s) = c + dc (s - s0), tau(s) = t + dt (s - s0)
    double s0, c[3], dc[3], t, dt;
  };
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
  double m_lo = 0, m_invWidth = 0;
};

}  // namespace tetvr::transfer
