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
#if defined(__AVX2__)
#include <immintrin.h>
#elif defined(__SSE2__)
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

#if defined(__SSE2__)
// Doubles in SIMD lanes with double's arithmetic, so that the polynomials
// below are written once and evaluate one segment (T = double), two
// (T = Lanes, SSE2) or four (T = Lanes4, AVX) with the same operations,
// hence the same bits per lane.
template <int W>
struct Simd;  // W lanes: the vector type and its four operations
template <>
struct Simd<2> {
  using V = __m128d;
  static V set1(double x) { return _mm_set1_pd(x); }
  static V add(V x, V y) { return _mm_add_pd(x, y); }
  static V sub(V x, V y) { return _mm_sub_pd(x, y); }
  static V mul(V x, V y) { return _mm_mul_pd(x, y); }
};
#if defined(__AVX2__)
template <>
struct Simd<4> {
  using V = __m256d;
  static V set1(double x) { return _mm256_set1_pd(x); }
  static V add(V x, V y) { return _mm256_add_pd(x, y); }
  static V sub(V x, V y) { return _mm256_sub_pd(x, y); }
  static V mul(V x, V y) { return _mm256_mul_pd(x, y); }
};
#endif
template <int W>
struct LanesOf {
  using S = Simd<W>;
  typename S::V v;
  explicit LanesOf(double x) : v(S::set1(x)) {}
  explicit LanesOf(typename S::V x) : v(x) {}
};
template <int W>
inline LanesOf<W> operator+(LanesOf<W> x, LanesOf<W> y) { return LanesOf<W>(Simd<W>::add(x.v, y.v)); }
template <int W>
inline LanesOf<W> operator-(LanesOf<W> x, LanesOf<W> y) { return LanesOf<W>(Simd<W>::sub(x.v, y.v)); }
template <int W>
inline LanesOf<W> operator*(LanesOf<W> x, LanesOf<W> y) { return LanesOf<W>(Simd<W>::mul(x.v, y.v)); }
template <int W>
inline LanesOf<W> operator+(LanesOf<W> x, double y) { return x + LanesOf<W>(y); }
template <int W>
inline LanesOf<W> operator-(double x, LanesOf<W> y) { return LanesOf<W>(x) - y; }
template <int W>
inline LanesOf<W> operator*(double x, LanesOf<W> y) { return LanesOf<W>(x) * y; }
template <int W>
inline LanesOf<W> operator*(LanesOf<W> x, double y) { return x * LanesOf<W>(y); }
using Lanes = LanesOf<2>;
#if defined(__AVX2__)
using Lanes4 = LanesOf<4>;
#endif
#endif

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
Attenuation attenuationThick(double a, double b);
}  // namespace detail

// Inline: thin segments (the common case) are two short polynomials, exact to
// ~1e-14 with no cancellation (three tiers of length by optical depth);
// thicker ones go to the closed forms.
inline Attenuation attenuation(double a, double b) {
  if (a < 0) a = 0;
  if (b < 0) b = 0;
  const int tier = detail::polynomialTier(a > b ? a : b);
  if (!tier) return detail::attenuationThick(a, b);
  double P, A;
  detail::tierPA(tier, a, b, P, A);
  return {P, A - P, A};
}
#if defined(__SSE2__)
// attenuation() for two segments in lanes, each lane with its own tier, when
// both lie within the polynomial tiers; false otherwise (then take
// attenuation() per segment).
inline bool attenuation2(detail::Lanes a, detail::Lanes b, detail::Lanes& P, detail::Lanes& Q, detail::Lanes& A) {
  const __m128d zero = _mm_setzero_pd();
  a.v = _mm_and_pd(a.v, _mm_cmpge_pd(a.v, zero));  // negative depths (rounding) count as zero
  b.v = _mm_and_pd(b.v, _mm_cmpge_pd(b.v, zero));
  alignas(16) double mx[2];
  _mm_store_pd(mx, _mm_max_pd(a.v, b.v));
  const int t0 = detail::polynomialTier(mx[0]), t1 = detail::polynomialTier(mx[1]);
  if (!t0 || !t1) return false;
  detail::tierPA(t0, a, b, P, A);
  if (t1 != t0) {  // lane 1 from its own tier
    detail::Lanes P1(0.0), A1(0.0);
    detail::tierPA(t1, a, b, P1, A1);
    P.v = _mm_move_sd(P1.v, P.v), A.v = _mm_move_sd(A1.v, A.v);  // (lane 0 of the first, lane 1 of the second)
  }
  Q = A - P;
  return true;
}
#endif
#if defined(__AVX2__)
// attenuation() for four segments in AVX lanes, all with the tier of the
// deepest (a longer polynomial is never less exact); false if that one needs
// the closed forms.
inline bool attenuation4(detail::Lanes4 a, detail::Lanes4 b, detail::Lanes4& P, detail::Lanes4& Q, detail::Lanes4& A) {
  const __m256d zero = _mm256_setzero_pd();
  a.v = _mm256_and_pd(a.v, _mm256_cmp_pd(a.v, zero, _CMP_GE_OQ));  // negative depths (rounding) count as zero
  b.v = _mm256_and_pd(b.v, _mm256_cmp_pd(b.v, zero, _CMP_GE_OQ));
  const __m256d mx = _mm256_max_pd(a.v, b.v);
  const __m128d m2 = _mm_max_pd(_mm256_castpd256_pd128(mx), _mm256_extractf128_pd(mx, 1));
  const int tier = detail::polynomialTier(_mm_cvtsd_f64(_mm_max_sd(m2, _mm_unpackhi_pd(m2, m2))));
  if (!tier) return false;
  detail::tierPA(tier, a, b, P, A);
  Q = A - P;
  return true;
}
#endif

// Scaled complementary error function exp(x^2) erfc(x) and Dawson's integral
// exp(-x^2) * integral_0^x exp(t^2) dt, for x >= 0.
double erfcx(double x);
double dawson(double x);

}  // namespace tetvr::transfer
