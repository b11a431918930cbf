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
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

// P(a, b) by Horner in a, truncated at total order N (error below
// max(a, b)^(N+1) / ((N+1)! (N+2))).
template <int N>
inline double smallP(double a, double b) {
  double P = 0;
  for (int r = N; r >= 0; --r) {
    double inner = 0;
    for (int t = N - r; t >= 0; --t) inner = inner * b + kSmall.c[r][t];
    P = P * a + inner;
  }
  return P;
}
// 1 - exp(-m) for small m, nested: m (1 - m/2 (1 - m/3 (...))).
template <int N>
inline double smallA(double m) {
  double A = 0;
  for (int n = N; n >= 1; --n) A = m * (1.0 / n) * (1.0 - A);
  return A;
}
// The same two for the thinnest segments (N = 4 and 6), by Estrin's scheme:
// fewer operations and shorter dependency chains than Horner's.
inline double smallP4(double a, double b) {
  const auto& c = kSmall.c;
  const double a2 = a * a, b2 = b * b, ab = a * b;
  const double L = c[1][0] * a + c[0][1] * b;
  const double Q = c[2][0] * a2 + c[1][1] * ab + c[0][2] * b2;
  const double U = (c[3][0] * a + c[2][1] * b) + (c[4][0] * a2 + c[3][1] * ab + c[2][2] * b2);
  const double V = (c[1][2] * a + c[0][3] * b) + (c[1][3] * ab + c[0][4] * b2);
  return (L + Q) + (a2 * U + b2 * V);
}
inline double smallA6(double m) {
  const double m2 = m * m;
  const double e0 = 1 - m * 0.5, e1 = 1.0 / 6 - m * (1.0 / 24), e2 = 1.0 / 120 - m * (1.0 / 720);
  return m * (e0 + m2 * (e1 + m2 * e2));
}
#if defined(__SSE2__)
// The same two in SSE2 lanes, operation for operation (the same bits per lane).
inline __m128d smallP4(__m128d a, __m128d b) {
  const auto& c = kSmall.c;
  auto k = [](double v) { return _mm_set1_pd(v); };
  const __m128d a2 = _mm_mul_pd(a, a), b2 = _mm_mul_pd(b, b), ab = _mm_mul_pd(a, b);
  const __m128d L = _mm_add_pd(_mm_mul_pd(k(c[1][0]), a), _mm_mul_pd(k(c[0][1]), b));
  const __m128d Q =
      _mm_add_pd(_mm_add_pd(_mm_mul_pd(k(c[2][0]), a2), _mm_mul_pd(k(c[1][1]), ab)), _mm_mul_pd(k(c[0][2]), b2));
  const __m128d U = _mm_add_pd(
      _mm_add_pd(_mm_mul_pd(k(c[3][0]), a), _mm_mul_pd(k(c[2][1]), b)),
      _mm_add_pd(_mm_add_pd(_mm_mul_pd(k(c[4][0]), a2), _mm_mul_pd(k(c[3][1]), ab)), _mm_mul_pd(k(c[2][2]), b2)));
  const __m128d V = _mm_add_pd(_mm_add_pd(_mm_mul_pd(k(c[1][2]), a), _mm_mul_pd(k(c[0][3]), b)),
                               _mm_add_pd(_mm_mul_pd(k(c[1][3]), ab), _mm_mul_pd(k(c[0][4]), b2)));
  return _mm_add_pd(_mm_add_pd(L, Q), _mm_add_pd(_mm_mul_pd(a2, U), _mm_mul_pd(b2, V)));
}
template <int N>
inline __m128d smallP(__m128d a, __m128d b) {
  __m128d P = _mm_setzero_pd();
  for (int r = N; r >= 0; --r) {
    __m128d inner = _mm_setzero_pd();
    for (int t = N - r; t >= 0; --t) inner = _mm_add_pd(_mm_mul_pd(inner, b), _mm_set1_pd(kSmall.c[r][t]));
    P = _mm_add_pd(_mm_mul_pd(P, a), inner);
  }
  return P;
}
template <int N>
inline __m128d smallA(__m128d m) {
  __m128d A = _mm_setzero_pd();
  for (int n = N; n >= 1; --n) A = _mm_mul_pd(_mm_mul_pd(m, _mm_set1_pd(1.0 / n)), _mm_sub_pd(_mm_set1_pd(1.0), A));
  return A;
}
inline __m128d smallA6(__m128d m) {
  auto k = [](double v) { return _mm_set1_pd(v); };
  const __m128d m2 = _mm_mul_pd(m, m);
  const __m128d e0 = _mm_sub_pd(k(1), _mm_mul_pd(m, k(0.5)));
  const __m128d e1 = _mm_sub_pd(k(1.0 / 6), _mm_mul_pd(m, k(1.0 / 24)));
  const __m128d e2 = _mm_sub_pd(k(1.0 / 120), _mm_mul_pd(m, k(1.0 / 720)));
  return _mm_mul_pd(m, _mm_add_pd(e0, _mm_mul_pd(m2, _mm_add_pd(e1, _mm_mul_pd(m2, e2)))));
}
#endif
Attenuation attenuationThick(double a, double b);
}  // namespace detail

// Inline: thin segments (the common case) are two short polynomials, exact to
// ~1e-14 with no cancellation (three tiers of length by optical depth);
// thicker ones go to the closed forms.
inline Attenuation attenuation(double a, double b) {
  if (a < 0) a = 0;
  if (b < 0) b = 0;
  const double mx = a > b ? a : b, m = 0.5 * (a + b);
  if (mx <= kThinDepth) {
    double P = detail::smallP4(a, b), A = detail::smallA6(m);
    return {P, A - P, A};
  }
  if (mx <= kSmallDepth) {
    double P = detail::smallP<6>(a, b), A = detail::smallA<8>(m);
    return {P, A - P, A};
  }
  if (mx <= kMidDepth) {
    double P = detail::smallP<8>(a, b), A = detail::smallA<10>(m);
    return {P, A - P, A};
  }
  return detail::attenuationThick(a, b);
}

// Scaled complementary error function exp(x^2) erfc(x) and Dawson's integral
// exp(-x^2) * integral_0^x exp(t^2) dt, for x >= 0.
double erfcx(double x);
double dawson(double x);

}  // namespace tetvr::transfer
