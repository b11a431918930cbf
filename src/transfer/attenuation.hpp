// The exact emission-absorption integral over one segment on which extinction
// tau and colour c vary linearly (Moreland and Angel, 2004, evaluated exactly
// instead of through their 2D table).
//
// With optical depths a = tau_front * L and b = tau_back * L, transmittance
// along the segment is T(u) = exp(-(a u + (b - a) u^2 / 2)), u in [0, 1], and
//   C = c_front * (1 - psi) + c_back * (psi - zeta),  A = 1 - zeta,
//   zeta = exp(-(a + b) / 2),  psi = integral_0^1 T(u) du.
// attenuation() returns P = 1 - psi, Q = psi - zeta and A, each to ~1e-13.
#pragma once
#include "simd/pack.hpp"

namespace tetvr::transfer {

// Below this optical depth (front and back) a segment is "thin": two short
// polynomials (smallP4, smallA6) are exact to ~1e-14.
inline constexpr double kThinDepth = 0.006;
// Below these, longer polynomials still are: smallP<6> and smallA<8>, then
// smallP<8> and smallA<10> (truncation below 1e-14 at 0.15).
inline constexpr double kSmallDepth = 0.032;
inline constexpr double kMidDepth = 0.15;

struct Attenuation {
  double P, Q, A;
};

namespace detail {
// Coefficients of the small-depth expansion P(a, b) = sum c[r][t] a^r b^t,
// 1 <= r + t <= 8, from T(u) = exp(-(a p(u) + b q(u))), p = u - u^2/2, q = u^2/2.
constexpr int kSmallOrder = 8;
struct SmallDepth {
  double c[kSmallOrder + 1][kSmallOrder + 1] = {};
  SmallDepth();
};
extern const SmallDepth kSmall;
Attenuation attenuationThick(double a, double b);
}  // namespace detail

// The polynomials are written once over T: double, or simd::Pack<W> (W
// segments in lanes, each with the same operations, hence the same bits).
// (In the instruction set's namespace: see simd/pack.hpp.)
inline namespace TETVR_ISA_NS {
namespace poly {
using detail::kSmall;

// P(a, b) by Horner in a, truncated at total order N (error below
// max(a, b)^(N+1) / ((N+1)! (N+2))).
template <int N, class T>
inline T smallP(T a, T b) {
  T P(0.0);
  for (int r = N; r >= 0; --r) {
    T inner(0.0);
    for (int t = N - r; t >= 0; --t) inner = inner * b + kSmall.c[r][t];
    P = P * a + inner;
  }
  return P;
}
// 1 - exp(-m) for small m, nested: m (1 - m/2 (1 - m/3 (...))).
template <int N, class T>
inline T smallA(T m) {
  T A(0.0);
  for (int n = N; n >= 1; --n) A = m * (1.0 / n) * (1.0 - A);
  return A;
}
// The same two for the thinnest segments (N = 4 and 6), by Estrin's scheme:
// fewer operations and shorter dependency chains than Horner's.
template <class T>
inline T smallP4(T a, T b) {
  const auto& c = kSmall.c;
  const T a2 = a * a, b2 = b * b, ab = a * b;
  const T L = c[1][0] * a + c[0][1] * b;
  const T Q = c[2][0] * a2 + c[1][1] * ab + c[0][2] * b2;
  const T U = (c[3][0] * a + c[2][1] * b) + (c[4][0] * a2 + c[3][1] * ab + c[2][2] * b2);
  const T V = (c[1][2] * a + c[0][3] * b) + (c[1][3] * ab + c[0][4] * b2);
  return (L + Q) + (a2 * U + b2 * V);
}
template <class T>
inline T smallA6(T m) {
  const T m2 = m * m;
  const T e0 = 1.0 - m * 0.5, e1 = 1.0 / 6 - m * (1.0 / 24), e2 = 1.0 / 120 - m * (1.0 / 720);
  return m * (e0 + m2 * (e1 + m2 * e2));
}
// Which polynomial tier a segment of largest optical depth mx takes (1 to 3),
// or 0 for the closed forms.
inline int polynomialTier(double mx) {
  return mx <= kThinDepth ? 1 : mx <= kSmallDepth ? 2 : mx <= kMidDepth ? 3 : 0;
}
// P and A = 1 - zeta of tier `tier` (see polynomialTier), depths a, b >= 0.
template <class T>
inline void tierPA(int tier, T a, T b, T& P, T& A) {
  const T m = 0.5 * (a + b);
  if (tier == 1) {
    P = smallP4(a, b), A = smallA6(m);
  } else if (tier == 2) {
    P = smallP<6>(a, b), A = smallA<8>(m);
  } else {
    P = smallP<8>(a, b), A = smallA<10>(m);
  }
}
}  // namespace poly

// Inline: thin segments (the common case) are two short polynomials, exact to
// ~1e-14 with no cancellation (three tiers of length by optical depth);
// thicker ones go to the closed forms.
inline Attenuation attenuation(double a, double b) {
  if (a < 0) a = 0;
  if (b < 0) b = 0;
  const int tier = poly::polynomialTier(a > b ? a : b);
  if (!tier) return detail::attenuationThick(a, b);
  double P, A;
  poly::tierPA(tier, a, b, P, A);
  return {P, A - P, A};
}
// attenuation() for W segments in lanes, each lane with its own tier (so
// the same bits as attenuation() per segment), when every lane lies within
// the polynomial tiers; false otherwise (then take attenuation() per
// segment).
template <int W>
inline bool attenuationLanes(simd::Pack<W> a, simd::Pack<W> b, simd::Pack<W>& P, simd::Pack<W>& Q, simd::Pack<W>& A) {
  using T = simd::Pack<W>;
  constexpr unsigned all = (1u << W) - 1;
  const T zero(0.0);
  a = select(a >= zero, a, zero);  // negative depths (rounding) count as zero
  b = select(b >= zero, b, zero);
  const T mx = max(a, b);
  if ((mx <= T(kMidDepth)).bits() != all) return false;
  const auto thin = mx <= T(kThinDepth), small = mx <= T(kSmallDepth);
  const unsigned tier1 = thin.bits(), tier2 = small.bits();
  if (tier1 == all) {
    poly::tierPA(1, a, b, P, A);
  } else {
    poly::tierPA(tier2 == all ? 2 : 3, a, b, P, A);
    T Pt(0.0), At(0.0);
    if (tier2 != all && tier2) {  // the lanes of tier 2 from their own tier
      poly::tierPA(2, a, b, Pt, At);
      P = select(small, Pt, P), A = select(small, At, A);
    }
    if (tier1) {
      poly::tierPA(1, a, b, Pt, At);
      P = select(thin, Pt, P), A = select(thin, At, A);
    }
  }
  Q = A - P;
  return true;
}

}  // inline namespace TETVR_ISA_NS

// Scaled complementary error function exp(x^2) erfc(x) and Dawson's integral
// exp(-x^2) * integral_0^x exp(t^2) dt, for x >= 0.
double erfcx(double x);
double dawson(double x);

}  // namespace tetvr::transfer
