// Surfaces and depth on the CLI (--depth-in, --color-in, --depth-out) and the
// z-buffer conversion (opaqueFromZBuffer), against independent values: the
// library's image for the same layer read back from the CLI's files, a
// z-buffer made here from analytic distances by OpenGL's formulas.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "reference/reference_integrator.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/surfaces.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

struct Run {
  int code;
  std::string out;
};

Run run(const std::string& args) {
  static int calls = 0;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  std::string log = test::outputPath(std::string("depthcli.") + info->name() + "." + std::to_string(++calls) + ".log");
  int st = std::system((std::string(TETVR_CLI) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), ss.str()};
}

// The distance along pixel (x, y)'s ray to the plane through the box's centre facing the camera.
double planeDistance(const Camera& cam, int W, int H, int x, int y, Vec3 centre) {
  const test::Ray r = test::pixelRay(cam, W, H, x, y);
  const Vec3 f = normalize(cam.focalPoint - cam.position);
  return dot(f, centre - r.origin) / dot(f, r.dir);
}

}  // namespace

TEST(DepthCli, DepthInColorInAndDepthOut) {
  const std::string vtu = test::outputPath("depthcli_box.vtu");
  ASSERT_EQ(run("generate wing --cells 10000 --out " + vtu).code, 0);
  const int W = 40, H = 32;
  const TetMesh mesh = loadTetMesh(vtu, {});
  const Bounds b = mesh.bounds();
  const Camera cam = presetCamera("iso", b, false, double(W) / H);
  // The layer: a plane through the centre, colour varying over the image, no surface on the top rows.
  std::vector<float> d(size_t(W) * size_t(H)), c(size_t(W) * size_t(H) * 4);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * size_t(W) + size_t(x);
      d[p] = y < 4 ? std::numeric_limits<float>::infinity() : float(planeDistance(cam, W, H, x, y, b.center()));
      const float a = 0.25f + 0.75f * float(x) / float(W);
      c[p * 4 + 0] = a * 0.2f, c[p * 4 + 1] = a * 0.6f, c[p * 4 + 2] = a * 0.9f, c[p * 4 + 3] = a;
    }
  const std::string dIn = test::outputPath("depthcli_d.npy"), cIn = test::outputPath("depthcli_c.npy");
  writeNpyFloats(dIn, d, {H, W});
  writeNpyFloats(cIn, c, {H, W, 4});
  const std::string raw = test::outputPath("depthcli_raw.npy"), dOut = test::outputPath("depthcli_dout.npy");
  auto r = run("render " + vtu + " --view iso --size 40x32 --out '' --early-termination 1 --regions 16 --threads 1 --raw " +
               raw + " --depth-in " + dIn + " --color-in " + cIn + " --depth-out " + dOut + " --depth-out-opacity 0.4");
  ASSERT_EQ(r.code, 0) << r.out;
  // The library with the same layer: the same image and depth, bit for bit.
  RenderOptions o;
  o.width = W, o.height = H, o.regions = 16, o.threads = 1, o.earlyTermination = 1;
  FrameGeometry g;
  g.opaque = OpaqueLayer(W, H);
  g.opaque.distance = d, g.opaque.rgba = c, g.depthOutOpacity = 0.4;
  const Image want = Renderer(mesh, o).render(cam, defaultTransferFunction(mesh.scalarMin, mesh.scalarMax, b.diagonal()), g);
  const Image got = readNpy(raw);
  EXPECT_EQ(got.rgba, want.rgba);
  std::vector<long> shape;
  const std::vector<float> depth = readNpyFloats(dOut, shape);
  ASSERT_EQ(shape, (std::vector<long>{H, W}));
  EXPECT_EQ(depth, want.depth);
  size_t finite = 0;
  for (float v : depth) finite += std::isfinite(v);
  EXPECT_GT(finite, size_t(W * H / 4)) << "the plane and the volume reach 0.4 on many pixels";
}

TEST(DepthCli, BadLayersAreErrorsNamingTheFile) {
  const std::string vtu = test::outputPath("depthcli_box2.vtu");
  ASSERT_EQ(run("generate wing --cells 10000 --out " + vtu).code, 0);
  const std::string base = "render " + vtu + " --size 8x6 --out '' ";
  const std::string wrong = test::outputPath("depthcli_wrong.npy"), nan = test::outputPath("depthcli_nan.npy"),
                    good = test::outputPath("depthcli_good.npy"), cnan = test::outputPath("depthcli_cnan.npy");
  writeNpyFloats(wrong, std::vector<float>(6 * 7, 1.0f), {6, 7});
  std::vector<float> v(48, 1.0f);
  writeNpyFloats(good, v, {6, 8});
  v[7] = std::nanf("");
  writeNpyFloats(nan, v, {6, 8});
  std::vector<float> cv(48 * 4, 0.5f);
  cv[9] = std::nanf("");
  writeNpyFloats(cnan, cv, {6, 8, 4});
  for (const auto& [args, file] : std::vector<std::pair<std::string, std::string>>{
           {"--depth-in " + wrong, wrong},
           {"--depth-in " + nan, nan},
           {"--depth-in " + good + " --color-in " + good, good},
           {"--depth-in " + good + " --color-in " + cnan, cnan},
           {"--depth-in " + test::outputPath("depthcli_missing.npy"), "depthcli_missing.npy"}}) {
    auto r = run(base + args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.out.find(file), std::string::npos) << args << ": " << r.out;
  }
  auto r = run(base + "--color-in " + good);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--color-in needs --depth-in"), std::string::npos) << r.out;
  r = run(base + "--depth-out " + test::outputPath("depthcli_o.npy") + " --depth-out-opacity 0");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--depth-out-opacity"), std::string::npos) << r.out;
}

// A z-buffer made here from analytic eye depths by OpenGL's projection
// (window z = (1/n - 1/d) / (1/n - 1/f), or (d - n) / (f - n) parallel),
// rows bottom-up, back to distances along the contract's rays.
TEST(DepthCli, ZBufferGivesTheDistancesAlongTheRays) {
  const Bounds b = generateKuhnBox(2, Vec3(0, 0, 0), Vec3(1, 1, 1), 0, Vec3(1, 0, 0)).bounds();
  for (bool parallel : {false, true}) {
    const Camera cam = presetCamera("iso", b, parallel, 1.25);
    const int W = 20, H = 16;
    const double n = 0.3, f = 7.5;
    const Vec3 fwd = normalize(cam.focalPoint - cam.position);
    std::vector<float> z(size_t(W) * size_t(H));
    std::vector<double> want(z.size());
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const test::Ray r = test::pixelRay(cam, W, H, x, y);
        const double t = planeDistance(cam, W, H, x, y, b.center() + Vec3(0.1 * x / W, 0, 0.05 * y / H));
        const double eye = t * dot(r.dir, fwd);  // depth along the view axis
        const double wz = parallel ? (eye - n) / (f - n) : (1 / n - 1 / eye) / (1 / n - 1 / f);
        const int row = H - 1 - y;
        z[size_t(row) * size_t(W) + size_t(x)] = x == 3 ? 1.0f : float(wz);
        want[size_t(y) * size_t(W) + size_t(x)] = x == 3 ? std::numeric_limits<double>::infinity() : t;
      }
    const OpaqueLayer layer = opaqueFromZBuffer(z.data(), W, H, cam, n, f);
    ASSERT_EQ(layer.width, W);
    ASSERT_EQ(layer.distance.size(), want.size());
    for (size_t p = 0; p < want.size(); ++p) {
      if (std::isinf(want[p])) {
        EXPECT_TRUE(std::isinf(layer.distance[p]));
        continue;
      }
      // float z holds ~7 digits; a perspective buffer loses more far away (~ d^2 / n).
      EXPECT_NEAR(layer.distance[p], want[p], (parallel ? 1e-6 : 2e-5) * want[p] * (parallel ? 1 : want[p] / n))
          << (parallel ? "parallel" : "perspective") << " pixel " << p;
    }
  }
  std::vector<float> bad(4, 0.5f);
  bad[2] = 1.5f;
  EXPECT_THROW(opaqueFromZBuffer(bad.data(), 2, 2, presetCamera("iso", b, false), 0.1, 10), InputError);
  EXPECT_THROW(opaqueFromZBuffer(bad.data(), 2, 2, presetCamera("iso", b, false), 0.0, 10), InputError);
}
