// Five-point Gauss-Legendre nodes and weights on [-1, 1], in long double,
// for the tests' independent quadratures (one copy for every test).
#pragma once

namespace tetvr::test {

inline constexpr long double kGaussX[5] = {-0.906179845938663992797627L, -0.538469310105683091036314L, 0.0L,
                                           0.538469310105683091036314L, 0.906179845938663992797627L};
inline constexpr long double kGaussW[5] = {0.236926885056189087514264L, 0.478628670499366468041292L,
                                           0.568888888888888888888889L, 0.478628670499366468041292L,
                                           0.236926885056189087514264L};

}  // namespace tetvr::test
