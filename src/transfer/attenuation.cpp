#include "transfer/attenuation.hpp"

#include <array>
#include <cmath>

namespace tetvr::transfer {
namespace {

// Tables of local Taylor polynomials (degree 7) at x0 = i / 32 on [0, 12].
constexpr int kPerUnit = 32, kDegree = 7;
constexpr double kTableEnd = 12.0;
constexpr int kNodes = int(kTableEnd * kPerUnit) + 1;
using Table = std::array<std::array<double, kDegree + 1>, kNodes>;

// Local Taylor coefficients from the ODE y' = alpha x y + beta (long double).
void taylor(long double x0, long double y0, long double alpha, long double beta, long double* c, int n) {
  c[0] = y0;
  c[1] = alpha * x0 * c[0] + beta;
  for (int k = 1; k + 1 < n; ++k) c[k + 1] = (alpha * x0 * c[k] + alpha * c[k - 1]) / (k + 1);
}

const Table& erfcxTable() {
  static const Table t = [] {
    Table tab{};
    const long double twoOverSqrtPi = 1.1283791670955125738961589031215452L;
    for (int i = 0; i < kNodes; ++i) {
      long double x0 = (long double)i / kPerUnit;
      long double y0 = expl(x0 * x0) * erfcl(x0);
      long double c[kDegree + 1];
      taylor(x0, y0, 2.0L, -twoOverSqrtPi, c, kDegree + 1);
      for (int k = 0; k <= kDegree; ++k) tab[size_t(i)][size_t(k)] = double(c[k]);
    }
    return tab;
  }();
  return t;
}

const Table& dawsonTable() {
  static const Table t = [] {
    Table tab{};
    // Integrate D' = 1 - 2 x D from D(0) = 0 with 30-term Taylor steps; the
    // homogeneous solution decays, so the stepping is stable.
    long double y = 0;
    for (int i = 0; i < kNodes; ++i) {
      long double x0 = (long double)i / kPerUnit;
      long double c[30];
      taylor(x0, y, -2.0L, 1.0L, c, 30);
      for (int k = 0; k <= kDegree; ++k) tab[size_t(i)][size_t(k)] = double(c[k]);
      long double h = 1.0L / kPerUnit, s = 0, p = 1;
      for (int k = 0; k < 30; ++k, p *= h) s += c[k] * p;
      y = s;
    }
    return tab;
  }();
  return t;
}

inline double evalTable(const Table& tab, double x) {
  int i = int(x * kPerUnit + 0.5);
  double t = x - double(i) / kPerUnit;
  const auto& c = tab[size_t(i)];
  double r = c[kDegree];
  for (int k = kDegree - 1; k >= 0; --k) r = r * t + c[size_t(k)];
  return r;
}

// Asymptotic series sum_n (+-1)^n (2n-1)!! / (2x^2)^n, for x >= 12.
inline double asymptotic(double x, double sign) {
  double z = 1.0 / (2.0 * x * x), term = 1.0, sum = 1.0;
  for (int n = 1; n <= 12; ++n) {
    term *= sign * (2 * n - 1) * z;
    sum += term;
  }
  return sum;
}

}  // namespace

double erfcx(double x) {
  if (x < kTableEnd) return evalTable(erfcxTable(), x);
  return asymptotic(x, -1.0) * 0.56418958354775628695 / x;  // 1 / (x sqrt(pi))
}

double dawson(double x) {
  if (x < kTableEnd) return evalTable(dawsonTable(), x);
  return asymptotic(x, 1.0) * 0.5 / x;
}

namespace detail {

SmallDepth::SmallDepth() {
  double fact[kSmallOrder + 1] = {1};
  for (int i = 1; i <= kSmallOrder; ++i) fact[i] = fact[i - 1] * i;
  for (int r = 0; r <= kSmallOrder; ++r)
    for (int t = 0; r + t <= kSmallOrder; ++t) {
      if (r + t == 0) continue;
      // I(r, t) = int_0^1 u^r (1 - u/2)^r u^(2t) / 2^t du
      double I = 0, binom = 1;
      for (int i = 0; i <= r; ++i) {
        I += binom * std::pow(-0.5, i) / (std::pow(2.0, t) * (r + i + 2 * t + 1));
        binom = binom * (r - i) / (i + 1);
      }
      double sign = ((r + t) % 2) ? 1.0 : -1.0;
      c[r][t] = sign * I / (fact[r] * fact[t]);
    }
}
const SmallDepth kSmall;

Attenuation attenuationThick(double a, double b) {
  const double m = 0.5 * (a + b);
  if (a <= 0.125 && b <= 0.125) {
    double P = poly::smallP<kSmallOrder>(a, b), A = poly::smallA<10>(m);
    return {P, A - P, A};
  }
  const double zeta = std::exp(-m);
  const double A = -std::expm1(-m);
  const double k = b - a;
  double psi;
  if (std::fabs(k) <= 1e-9 * (a + b)) {
    psi = A / m;
  } else if (k > 0) {
    double r = std::sqrt(2.0 * k);
    psi = 1.7724538509055160273 / r * (erfcx(a / r) - zeta * erfcx(b / r));
  } else {
    double r = std::sqrt(-2.0 * k);
    psi = 2.0 / r * (dawson(a / r) - zeta * dawson(b / r));
  }
  double P = 1.0 - psi, Q = psi - zeta;
  return {P < 0 ? 0 : P, Q < 0 ? 0 : Q, A};
}

}  // namespace detail
}  // namespace tetvr::transfer
