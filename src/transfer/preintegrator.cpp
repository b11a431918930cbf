#include "transfer/preintegrator.hpp"

#include <algorithm>
#include <cmath>

#include "transfer/attenuation.hpp"

namespace tetvr::transfer {

PreIntegrator::PreIntegrator(const TransferFunction& tf) {
  for (auto& c : tf.colors) m_breaks.push_back(c[0]);
  for (auto& o : tf.opacity) m_breaks.push_back(o[0]);
  std::sort(m_breaks.begin(), m_breaks.end());
  m_breaks.erase(std::unique(m_breaks.begin(), m_breaks.end()), m_breaks.end());
  // An interval between control points: each end takes the TF's limit from
  // inside the interval (at a step, the side's own value).
  auto make = [&](double s0, double s1, bool startFromBelow, bool endFromBelow) {
    Interval iv{};
    iv.s0 = s0;
    auto c0 = tf.colorLimit(s0, startFromBelow), c1 = tf.colorLimit(s1, endFromBelow);
    double w = s1 > s0 ? 1.0 / (s1 - s0) : 0.0;
    for (int k = 0; k < 3; ++k) {
      iv.c[k] = c0[size_t(k)];
      iv.dc[k] = (c1[size_t(k)] - c0[size_t(k)]) * w;
    }
    iv.t = tf.tauLimit(s0, startFromBelow);
    iv.dt = (tf.tauLimit(s1, endFromBelow) - iv.t) * w;
    return iv;
  };
  m_intervals.push_back(make(m_breaks.front(), m_breaks.front(), true, true));  // s below the first point
  for (size_t i = 0; i + 1 < m_breaks.size(); ++i) m_intervals.push_back(make(m_breaks[i], m_breaks[i + 1], false, true));
  m_intervals.push_back(make(m_breaks.back(), m_breaks.back(), false, false));  // above the last point
  for (size_t k = 0; k < m_intervals.size(); ++k) {
    const Interval& iv = m_intervals[k];
    const double w = k > 0 && k + 1 < m_intervals.size() ? m_breaks[k] - m_breaks[k - 1] : 0.0;
    m_extremes.tau = std::max({m_extremes.tau, std::fabs(iv.t), std::fabs(iv.t + iv.dt * w)});
    m_extremes.dtau = std::max(m_extremes.dtau, std::fabs(iv.dt));
    for (int c = 0; c < 3; ++c) {
      m_extremes.c = std::max({m_extremes.c, std::fabs(iv.c[c]), std::fabs(iv.c[c] + iv.dc[c] * w)});
      m_extremes.dc = std::max(m_extremes.dc, std::fabs(iv.dc[c]));
    }
  }
  // A uniform lookup for the interval of a scalar value.
  const int nbins = kBins;
  m_lo = m_breaks.front();
  double span = m_breaks.back() - m_lo;
  m_invWidth = span > 0 ? nbins / span : 0;
  m_bins.resize(nbins + 1);
  for (int b = 0; b <= nbins; ++b) {
    double s0 = span > 0 ? m_lo + b / m_invWidth : m_lo;
    m_bins[size_t(b)] = int(std::upper_bound(m_breaks.begin(), m_breaks.end(), s0) - m_breaks.begin());
  }
  // Bin b is clean when no control point lies after the start of bin b - 1
  // and at or before the start of bin b + 2.
  m_clean.assign(nbins, -1);
  if (span > 0)
    for (int b = 1; b + 2 <= nbins; ++b)
      if (m_bins[size_t(b - 1)] == m_bins[size_t(b + 2)]) m_clean[size_t(b)] = m_bins[size_t(b - 1)];
}

void PreIntegrator::integrateAny(double sf, double sb, double L, float out[4]) const { integrate(sf, sb, L, out); }

void PreIntegrator::integrateInAny(int k, double sf, double sb, double L, float out[4]) const {
  integrateIn(k, sf, sb, L, out);
}

void PreIntegrator::integrateSplit(double sf, double sb, double L, float out[4]) const {
  double C[3] = {0, 0, 0}, A = 0;
  int k = intervalOf(sf);
  const int last = intervalOf(sb);
  if (L > 0) {
    const double ds = sb - sf;
    double s0 = sf;
    while (true) {
      // The piece runs from s0 to the next control point towards sb, or to sb.
      double s1 = sb;
      int next = k;
      if (ds > 0 && k < last) {
        s1 = m_breaks[size_t(k)];
        next = k + 1;
      } else if (ds < 0 && k > last) {
        s1 = m_breaks[size_t(k - 1)];
        next = k - 1;
      }
      const Interval& iv = m_intervals[size_t(k)];
      double len = ds != 0 ? L * (s1 - s0) / ds : L;
      double t0 = iv.t + iv.dt * (s0 - iv.s0), t1 = iv.t + iv.dt * (s1 - iv.s0);
      Attenuation at = attenuation(t0 * len, t1 * len);
      double T = 1.0 - A;
      for (int c = 0; c < 3; ++c) {
        double c0 = iv.c[c] + iv.dc[c] * (s0 - iv.s0), c1 = iv.c[c] + iv.dc[c] * (s1 - iv.s0);
        C[c] += T * (c0 * at.P + c1 * at.Q);
      }
      A += T * at.A;
      if (next == k) break;
      k = next;
      s0 = s1;
    }
  }
  out[0] = float(C[0]);
  out[1] = float(C[1]);
  out[2] = float(C[2]);
  out[3] = float(A);
}

}  // namespace tetvr::transfer
