// Transfer function parsing and the segment integral with control points
// inside the segment, against the reference integrator's fine sub-steps.
#include <gtest/gtest.h>

#include <random>

#include "reference/reference_integrator.hpp"
#include "tetvr/transfer.hpp"
#include "transfer/preintegrator.hpp"

using namespace tetvr;

TEST(TransferFunction, ParsesTetvrAndParaViewFormats) {
  auto a = parseTransferFunction(R"({"colors":[[0,1,0,0],[1,0,0,1]],"opacity":[[0,0],[1,0.5]],
                                     "unit_distance":2,"background":[1,1,1]})", "a.json");
  EXPECT_DOUBLE_EQ(a.unitDistance, 2);
  EXPECT_DOUBLE_EQ(a.alpha(0.5), 0.25);
  EXPECT_DOUBLE_EQ(a.color(2.0)[2], 1.0);  // clamped
  auto p = parseTransferFunction(R"([{"Name":"x","ColorSpace":"RGB","RGBPoints":[10,0,0,0, 20,1,1,1],
                                      "Points":[10,0,0.5,0, 20,1,0.5,0]}])", "p.json");
  EXPECT_DOUBLE_EQ(p.alpha(15), 0.5);
  p.rescale(0, 1);
  EXPECT_DOUBLE_EQ(p.color(0.5)[0], 0.5);
  EXPECT_THROW(parseTransferFunction("{\"colors\": 3}", "bad.json"), InputError);
  EXPECT_THROW(parseTransferFunction("{nope", "bad.json"), InputError);
  EXPECT_THROW(parseTransferFunction(R"({"colors":[[0,1,1,1]],"opacity":[[0,2]]})", "bad.json"), InputError);
}

TEST(PreIntegrator, ExactAcrossControlPointsAndLongSegments) {
  TransferFunction tf;
  tf.colors = {{0, 0.1, 0.2, 0.9}, {0.3, 0.9, 0.1, 0.1}, {0.35, 1, 1, 0}, {1, 0.2, 0.7, 0.3}};
  tf.opacity = {{0, 0}, {0.4, 0.05}, {0.42, 1.0}, {0.45, 0.0}, {1, 0.6}};  // a sharp spike
  tf.unitDistance = 0.1;
  transfer::PreIntegrator pre(tf);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> s(-0.2, 1.2), l(0, 1);
  double worst = 0;
  for (int t = 0; t < 400; ++t) {
    double s0 = s(rng), s1 = t % 10 ? s(rng) : s0, L = std::pow(10.0, -3 + 4 * l(rng));
    float got[4];
    pre.integrate(s0, s1, L, got);
    double C[3] = {0, 0, 0}, T = 1;
    test::integrateSegment(tf, s0, s1, L, C, T, 20000);
    double want[4] = {C[0], C[1], C[2], 1 - T};
    for (int k = 0; k < 4; ++k) worst = std::max(worst, std::fabs(got[k] - want[k]));
  }
  EXPECT_LT(worst, 2e-6);
}
