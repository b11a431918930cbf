// One lane type for the hot kernels: Pack<W> holds W doubles and does what
// the kernels need (arithmetic, square root, max, comparisons into a Mask,
// select, loads and stores, conversion to float) with double's IEEE
// operations in every lane, so a computation written once over Pack<W>
// gives the same bits per lane for every W: W = 1 (a double), 2 (SSE2),
// 4 (AVX2), 8 (AVX-512F), as far as the compiler targets them.
//
// Everything here sits in the inline namespace TETVR_ISA_NS (one per
// instruction set a translation unit is built for: see src/CMakeLists.txt,
// the span kernels), so code built for AVX2 never shares a symbol with the
// baseline build and no AVX instruction can reach a CPU without it.
#pragma once
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#ifndef TETVR_ISA_NS
#define TETVR_ISA_NS base
#endif

namespace tetvr::simd {
inline namespace TETVR_ISA_NS {

template <int W>
struct Pack;

// The widest pack this translation unit is built for.
#if defined(__AVX512F__)
inline constexpr int kWidest = 8;
#elif defined(__AVX2__)
inline constexpr int kWidest = 4;
#elif defined(__SSE2__)
inline constexpr int kWidest = 2;
#else
inline constexpr int kWidest = 1;
#endif

// The operations every vector width spells alike, from its width, its
// intrinsics' prefix (_mm, _mm256, _mm512), its vector and mask types and
// how a mask becomes bits: one definition for the three.
#define TETVR_PACK_ARITHMETIC(W, P, V, M, BITS)                                        \
  static constexpr int kWidth = W;                                                     \
  struct Mask {                                                                        \
    M m;                                                                               \
    unsigned bits() const { return BITS; }                                             \
  };                                                                                   \
  V v;                                                                                 \
  Pack() = default;                                                                    \
  explicit Pack(V x) : v(x) {}                                                         \
  explicit Pack(double x) : v(P##_set1_pd(x)) {}                                       \
  static Pack load(const double* p) { return Pack(P##_loadu_pd(p)); }                  \
  void store(double* p) const { P##_storeu_pd(p, v); }                                 \
  friend Pack operator+(Pack a, Pack b) { return Pack(P##_add_pd(a.v, b.v)); }         \
  friend Pack operator-(Pack a, Pack b) { return Pack(P##_sub_pd(a.v, b.v)); }         \
  friend Pack operator*(Pack a, Pack b) { return Pack(P##_mul_pd(a.v, b.v)); }         \
  friend Pack operator/(Pack a, Pack b) { return Pack(P##_div_pd(a.v, b.v)); }         \
  friend Pack sqrt(Pack a) { return Pack(P##_sqrt_pd(a.v)); }                          \
  /* a > b ? a : b, per lane */                                                        \
  friend Pack max(Pack a, Pack b) { return Pack(P##_max_pd(a.v, b.v)); }

// Comparisons where the instruction set takes the predicate as an operand
// (AVX's _mm256_cmp_pd, AVX-512's _mm512_cmp_pd_mask); ordered, so NaN
// compares false, as in scalar code.
#define TETVR_PACK_COMPARE(CMP)                                                        \
  friend Mask operator>(Pack a, Pack b) { return {CMP(a.v, b.v, _CMP_GT_OQ)}; }        \
  friend Mask operator<=(Pack a, Pack b) { return {CMP(a.v, b.v, _CMP_LE_OQ)}; }       \
  friend Mask operator>=(Pack a, Pack b) { return {CMP(a.v, b.v, _CMP_GE_OQ)}; }

// --- one lane -------------------------------------------------------------------
template <>
struct Pack<1> {
  static constexpr int kWidth = 1;
  struct Mask {
    bool m;
    unsigned bits() const { return m ? 1u : 0u; }
  };
  double v;
  Pack() = default;
  explicit Pack(double x) : v(x) {}
  static Pack load(const double* p) { return Pack(p[0]); }
  static Pack iota(double first) { return Pack(first); }  // first, first + 1, ...
  void store(double* p) const { p[0] = v; }
  void storeFloat(float* p) const { p[0] = float(v); }
  friend Pack operator+(Pack a, Pack b) { return Pack(a.v + b.v); }
  friend Pack operator-(Pack a, Pack b) { return Pack(a.v - b.v); }
  friend Pack operator*(Pack a, Pack b) { return Pack(a.v * b.v); }
  friend Pack operator/(Pack a, Pack b) { return Pack(a.v / b.v); }
  friend Pack sqrt(Pack a) { return Pack(__builtin_sqrt(a.v)); }
  friend Pack max(Pack a, Pack b) { return Pack(a.v > b.v ? a.v : b.v); }
  friend Mask operator>(Pack a, Pack b) { return {a.v > b.v}; }
  friend Mask operator<=(Pack a, Pack b) { return {a.v <= b.v}; }
  friend Mask operator>=(Pack a, Pack b) { return {a.v >= b.v}; }
  friend Pack select(Mask m, Pack a, Pack b) { return m.m ? a : b; }
};

#if defined(__SSE2__)
// --- two lanes (SSE2) -----------------------------------------------------------------
template <>
struct Pack<2> {
  TETVR_PACK_ARITHMETIC(2, _mm, __m128d, __m128d, unsigned(_mm_movemask_pd(m)))
  static Pack iota(double first) { return Pack(_mm_set_pd(first + 1, first)); }
  void storeFloat(float* p) const {
    alignas(16) float f[4];
    _mm_store_ps(f, _mm_cvtpd_ps(v));
    p[0] = f[0], p[1] = f[1];
  }
  friend Mask operator>(Pack a, Pack b) { return {_mm_cmpgt_pd(a.v, b.v)}; }
  friend Mask operator<=(Pack a, Pack b) { return {_mm_cmple_pd(a.v, b.v)}; }
  friend Mask operator>=(Pack a, Pack b) { return {_mm_cmpge_pd(a.v, b.v)}; }
  friend Pack select(Mask m, Pack a, Pack b) { return Pack(_mm_or_pd(_mm_and_pd(m.m, a.v), _mm_andnot_pd(m.m, b.v))); }
};
#endif

#if defined(__AVX2__)
// --- four lanes (AVX2) ----------------------------------------------------------------
template <>
struct Pack<4> {
  TETVR_PACK_ARITHMETIC(4, _mm256, __m256d, __m256d, unsigned(_mm256_movemask_pd(m)))
  static Pack iota(double first) { return Pack(_mm256_set_pd(first + 3, first + 2, first + 1, first)); }
  void storeFloat(float* p) const { _mm_storeu_ps(p, _mm256_cvtpd_ps(v)); }
  TETVR_PACK_COMPARE(_mm256_cmp_pd)
  friend Pack select(Mask m, Pack a, Pack b) { return Pack(_mm256_blendv_pd(b.v, a.v, m.m)); }
};
#endif

#if defined(__AVX512F__)
// --- eight lanes (AVX-512F) ---------------------------------------------------------------
template <>
struct Pack<8> {
  TETVR_PACK_ARITHMETIC(8, _mm512, __m512d, __mmask8, unsigned(m))
  static Pack iota(double first) { return Pack(_mm512_add_pd(_mm512_set1_pd(first), _mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0))); }
  void storeFloat(float* p) const { _mm256_storeu_ps(p, _mm512_cvtpd_ps(v)); }
  TETVR_PACK_COMPARE(_mm512_cmp_pd_mask)
  friend Pack select(Mask m, Pack a, Pack b) { return Pack(_mm512_mask_blend_pd(m.m, b.v, a.v)); }
};
#endif

#undef TETVR_PACK_ARITHMETIC
#undef TETVR_PACK_COMPARE

// Mixed with scalars (a scalar is the same value in every lane).
template <int W>
inline Pack<W> operator+(Pack<W> a, double b) { return a + Pack<W>(b); }
template <int W>
inline Pack<W> operator-(double a, Pack<W> b) { return Pack<W>(a) - b; }
template <int W>
inline Pack<W> operator*(double a, Pack<W> b) { return Pack<W>(a) * b; }
template <int W>
inline Pack<W> operator*(Pack<W> a, double b) { return a * Pack<W>(b); }

// Scalars as their own one-lane "pack", so code templated on T runs on
// double too.
inline double select(bool m, double a, double b) { return m ? a : b; }

}  // namespace TETVR_ISA_NS
}  // namespace tetvr::simd
