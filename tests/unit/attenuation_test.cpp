// The exact segment integral against independent high-accuracy quadrature.
#include "quadrature.hpp"
#include "simd/pack.hpp"
#include "transfer/attenuation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using tetvr::transfer::attenuation;

namespace {
// psi = int_0^1 exp(-(a u + (b - a) u^2 / 2)) du by composite Gauss-Legendre in long double.
long double psiQuad(long double a, long double b) {
  const auto& x = tetvr::test::kGaussX;
  const auto& w = tetvr::test::kGaussW;
  const int n = 4000;
  long double s = 0;
  for (int i = 0; i < n; ++i) {
    long double c = (i + 0.5L) / n, h = 0.5L / n;
    for (int k = 0; k < 5; ++k) {
      long double u = c + h * x[k];
      s += w[k] * h * expl(-(a * u + 0.5L * (b - a) * u * u));
    }
  }
  return s;
}
}  // namespace

// Dawson's integral D(x) = int_0^x exp(t^2 - x^2) dt (an integrand <= 1) in long double.
long double dawsonQuad(long double x) {
  static const long double gx[5] = {-0.906179845938663992797627L, -0.538469310105683091036314L, 0.0L,
                                    0.538469310105683091036314L, 0.906179845938663992797627L};
  static const long double gw[5] = {0.236926885056189087514264L, 0.478628670499366468041292L,
                                    0.568888888888888888888889L, 0.478628670499366468041292L,
                                    0.236926885056189087514264L};
  // In w = x - t the integrand exp(-w (2x - w)) decays on a scale 1/(2x).
  long double h = std::min(0.01L, 0.02L / x), s = 0;
  for (long double a = 0; a < x; a += h) {
    long double b = std::min(x, a + h), c = 0.5L * (a + b), r = 0.5L * (b - a);
    for (int k = 0; k < 5; ++k) {
      long double w = c + r * gx[k];
      s += r * gw[k] * expl(-w * (2 * x - w));
    }
  }
  return s;
}

TEST(SpecialFunctions, AgainstIndependentEvaluations) {
  EXPECT_NEAR(tetvr::transfer::dawson(1.0), 0.5380795069127684, 1e-14);  // tabulated value
  for (double x : {0.01, 0.3, 0.92, 1.5, 2.7, 4.0, 7.3, 11.9, 12.1, 19.0, 40.0}) {
    double want = double(dawsonQuad(x));
    EXPECT_NEAR(tetvr::transfer::dawson(x), want, 1e-13 * want) << x;
  }
  for (double x = 0; x < 26; x += 0.0137) {
    long double ex = expl((long double)x * x) * erfcl((long double)x);
    EXPECT_NEAR(tetvr::transfer::erfcx(x), double(ex), 1e-13 * double(ex)) << x;
  }
}

TEST(Attenuation, MatchesQuadratureOverAllRegimes) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> e(-8, 3);
  double worst = 0;
  for (int t = 0; t < 3000; ++t) {
    double a = std::pow(10.0, e(rng)), b = std::pow(10.0, e(rng));
    if (t % 5 == 0) b = a * (1 + 1e-6 * e(rng));  // nearly constant extinction
    if (t % 7 == 0) b = 0;
    long double psi = psiQuad(a, b), zeta = expl(-0.5L * (a + b));
    auto at = attenuation(a, b);
    double eP = std::fabs(at.P - double(1 - psi)), eQ = std::fabs(at.Q - double(psi - zeta));
    double eA = std::fabs(at.A - double(1 - zeta));
    // Absolute accuracy, and relative accuracy for thin segments.
    double scale = std::min(1.0, 0.5 * (a + b));
    worst = std::max({worst, eP / scale, eQ / scale, eA / scale});
    ASSERT_LT(eP, 1e-11 * std::max(scale, 1e-3)) << "a=" << a << " b=" << b;
    ASSERT_LT(eQ, 1e-11 * std::max(scale, 1e-3)) << "a=" << a << " b=" << b;
    ASSERT_LT(eA, 1e-13) << "a=" << a << " b=" << b;
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Attenuation, PolynomialTiersHoldUpToTheirLimits) {
  // Depths around and between the tiers' limits (0.006, 0.032, 0.15) and just
  // past the last one, where the closed forms take over: each tier's
  // truncation stays at ~1e-14 absolute (the header's promise).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (double lim : {0.006, 0.032, 0.15, 0.2}) {
    for (int t = 0; t < 200; ++t) {
      double a = lim * (t % 3 == 0 ? 1 - 1e-9 * u(rng) : u(rng)), b = lim * u(rng);
      if (t % 2) std::swap(a, b);
      long double psi = psiQuad(a, b), zeta = expl(-0.5L * (a + b));
      double scale = 0.5 * (a + b);
      // P, Q, A of this segment (from any of the forms) against quadrature.
      auto expectExact = [&](double P, double Q, double A, const char* form) {
        EXPECT_LT(std::fabs(P - double(1 - psi)), 1e-12 * scale + 2e-14) << form << " a=" << a << " b=" << b;
        EXPECT_LT(std::fabs(Q - double(psi - zeta)), 1e-12 * scale + 2e-14) << form << " a=" << a << " b=" << b;
        EXPECT_LT(std::fabs(A - double(1 - zeta)), 1e-14) << form << " a=" << a << " b=" << b;
      };
      auto at = attenuation(a, b);
      expectExact(at.P, at.Q, at.A, "scalar");
#if defined(__SSE2__)
      // In lanes (simd::Pack<2>): this segment in lane 1, a thin one in
      // lane 0 (another tier when this one is not thin); each lane exactly
      // the scalar's bits.
      using Pack = tetvr::simd::Pack<2>;
      const double la[2] = {1e-4, a}, lb[2] = {2e-4, b};
      Pack P(0.0), Q(0.0), A(0.0);
      const bool lanes = tetvr::transfer::attenuationLanes<2>(Pack::load(la), Pack::load(lb), P, Q, A);
      EXPECT_EQ(lanes, std::max(a, b) <= tetvr::transfer::kMidDepth) << "a=" << a << " b=" << b;
      if (lanes) {
        double p[2], q[2], s[2];
        P.store(p), Q.store(q), A.store(s);
        expectExact(p[1], q[1], s[1], "two lanes");
        for (int l = 0; l < 2; ++l) {
          const auto one = attenuation(la[l], lb[l]);
          EXPECT_EQ(p[l], one.P) << "lane " << l;
          EXPECT_EQ(q[l], one.Q) << "lane " << l;
          EXPECT_EQ(s[l], one.A) << "lane " << l;
        }
      }
#endif
    }
  }
}
