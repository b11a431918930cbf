// Analytic scenes: a Kuhn-split box (six tetrahedra per cube) with a constant
// and with a linear field, viewed along every axis and along diagonals, both
// projections. Every covered pixel must equal the closed-form integral within
// 1e-5, and every pixel whose ray crosses the box interior must be covered.
// The views are set up so that pixel centres fall exactly on the grid's planes
// and edges: the tie rule is exercised on whole rows of pixels.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>

#include "quadrature.hpp"
#include "reference/reference_integrator.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

constexpr int kW = 65;                 // odd: the centre pixel lies on the box's mid planes
constexpr double kHalf = 32.0 / 65.0;  // 4 cubes of 8 pixels each in the axis views

// Ray-box slab intersection, box [-a, a]^3.
bool slab(const test::Ray& r, double a, double& t0, double& t1) {
  t0 = 0, t1 = 1e300;
  for (int k = 0; k < 3; ++k) {
    double o = r.origin[k], d = r.dir[k];
    if (d == 0) {
      if (o < -a || o > a) return false;
      continue;
    }
    double ta = (-a - o) / d, tb = (a - o) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
  }
  return t1 > t0;
}

// Exact integral along [t0, t1] for s(t) = s0 + ds t on a TF whose colour and
// opacity are linear over the field's range: Gauss-Legendre on a smooth
// integrand with the optical depth integrated in closed form.
void exactIntegral(const TransferFunction& tf, double sA, double sB, double L, double out[4]) {
  const double tau0 = tf.tau(sA), tau1 = tf.tau(sB);
  auto depth = [&](double t) { return tau0 * t + 0.5 * (tau1 - tau0) * t * t / L; };
  double x[5], w[5];
  for (int q = 0; q < 5; ++q) x[q] = double(test::kGaussX[q]), w[q] = double(test::kGaussW[q]);
  double C[3] = {0, 0, 0};
  const int panels = 200;
  for (int p = 0; p < panels; ++p) {
    double a = L * p / panels, b = L * (p + 1) / panels;
    for (int q = 0; q < 5; ++q) {
      double t = 0.5 * (a + b) + 0.5 * (b - a) * x[q];
      double s = sA + (sB - sA) * t / L;
      double wt = 0.5 * (b - a) * w[q] * tf.tau(s) * std::exp(-depth(t));
      auto c = tf.color(s);
      for (int k = 0; k < 3; ++k) C[k] += wt * c[size_t(k)];
    }
  }
  for (int k = 0; k < 3; ++k) out[k] = C[k];
  out[3] = 1.0 - std::exp(-depth(L));
}

struct Case {
  const char* name;
  Vec3 dir;
  bool parallel;
};

void runBox(bool linear, const Case& c) {
  Vec3 g = linear ? Vec3(0.7, -0.4, 0.9) : Vec3(0, 0, 0);
  TetMesh mesh = generateKuhnBox(4, {-kHalf, -kHalf, -kHalf}, {kHalf, kHalf, kHalf}, 1.0, g);
  TransferFunction tf;
  // Linear colour and opacity over the whole field range: no breakpoint inside.
  tf.colors = {{-0.5, 0.9, 0.1, 0.2}, {2.5, 0.1, 0.8, 0.6}};
  tf.opacity = {{-0.5, 0.2}, {2.5, 0.9}};
  tf.unitDistance = 0.5;
  Camera cam;
  cam.focalPoint = {0, 0, 0};
  cam.position = 3.0 * normalize(c.dir);
  cam.viewUp = std::fabs(c.dir.z) > 0.9 * length(c.dir) ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
  cam.parallel = c.parallel;
  cam.parallelScale = 1.0;
  cam.viewAngle = 40.0;
  RenderOptions opt;
  opt.width = opt.height = kW;
  opt.earlyTermination = 1.0;
  opt.regions = 7;
  Renderer r(mesh, opt);
  Image img = r.render(cam, tf);
  double worst = 0;
  int covered = 0, missing = 0;
  for (int j = 0; j < kW; ++j)
    for (int i = 0; i < kW; ++i) {
      test::Ray ray = test::pixelRay(cam, kW, kW, i, j);
      double a0, a1, b0, b1;
      bool inner = slab(ray, kHalf * (1 - 1e-9), a0, a1);
      bool outer = slab(ray, kHalf * (1 + 1e-9), b0, b1);
      const float* p = img.pixel(i, j);
      if (!outer) {
        EXPECT_EQ(p[3], 0.0f) << c.name << " pixel " << i << "," << j << " covered outside the box";
        continue;
      }
      if (p[3] == 0.0f) {
        if (inner) ++missing;  // a ray through the interior must be covered
        continue;
      }
      ++covered;
      auto sAt = [&](double t) { Vec3 q = ray.origin + t * ray.dir; return 1.0 + dot(g, q); };
      double want[4];
      exactIntegral(tf, sAt(b0), sAt(b1), b1 - b0, want);
      for (int k = 0; k < 4; ++k) worst = std::max(worst, std::fabs(p[k] - want[k]));
    }
  EXPECT_EQ(missing, 0) << c.name << ": pixels with rays through the interior left uncovered";
  EXPECT_GT(covered, 100) << c.name;
  EXPECT_LE(worst, 1e-5) << c.name << (linear ? " (linear field)" : " (constant field)");
}

const Case kCases[] = {
    {"+x.ortho", {1, 0, 0}, true},       {"-x.ortho", {-1, 0, 0}, true},     {"+y.ortho", {0, 1, 0}, true},
    {"-y.ortho", {0, -1, 0}, true},      {"+z.ortho", {0, 0, 1}, true},      {"-z.ortho", {0, 0, -1}, true},
    {"xy.ortho", {1, 1, 0}, true},       {"xyz.ortho", {1, 1, 1}, true},     {"x-yz.ortho", {1, -1, 1}, true},
    {"-x-y-z.ortho", {-1, -1, -1}, true}, {"+x.persp", {1, 0, 0}, false},    {"-z.persp", {0, 0, -1}, false},
    {"xy.persp", {1, 1, 0}, false},      {"xyz.persp", {1, 1, 1}, false},    {"-x-yz.persp", {-1, -1, 1}, false},
};

}  // namespace

// One test per view and field, so a failure names its case.
class AnalyticBox : public ::testing::TestWithParam<std::tuple<Case, bool>> {};

TEST_P(AnalyticBox, MatchesTheExactIntegral) { runBox(std::get<1>(GetParam()), std::get<0>(GetParam())); }

INSTANTIATE_TEST_SUITE_P(Views, AnalyticBox, ::testing::Combine(::testing::ValuesIn(kCases), ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<Case, bool>>& i) {
                           std::string n = std::get<0>(i.param).name;
                           std::string id;
                           for (char ch : n) id.push_back(ch == '+' ? 'p' : ch == '-' ? 'm' : ch == '.' ? '_' : ch);
                           n = id;
                           return n + (std::get<1>(i.param) ? "_linear" : "_constant");
                         });
