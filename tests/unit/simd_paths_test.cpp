// The span kernels' instruction sets: every path this CPU runs (scalar,
// SSE2, AVX2, AVX-512F) renders the same image, bit for bit, in
// orthographic and perspective views, with the camera inside the mesh
// (clipped cells), for point and cell data, and with a TF whose control
// points cut through the cells (segments split) and one whose steps and
// thick opacity take the closed forms; a path the CPU lacks is an
// InputError naming the ones it has. One failure names its path and view.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "scenes.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"

using namespace tetvr;

namespace {

struct PathCase {
  SimdPath path;
  bool cellData;
};

std::ostream& operator<<(std::ostream& os, const PathCase& c) {
  return os << simdPathName(c.path) << (c.cellData ? ", cell data" : ", point data");
}

std::vector<PathCase> cases() {
  std::vector<PathCase> out;
  for (SimdPath p : availableSimdPaths())
    if (p != SimdPath::Scalar)
      for (bool cells : {false, true}) out.push_back({p, cells});
  return out;
}

class SimdPaths : public ::testing::TestWithParam<PathCase> {};

TetMesh scene(bool cellData) {
  TetMesh m = generateWing(12000);
  if (cellData) {  // a value per cell: the mean of its nodes'
    m.cellScalars.resize(m.cells.size());
    for (size_t c = 0; c < m.cells.size(); ++c) {
      double s = 0;
      for (uint32_t v : m.cells[c].v) s += m.nodes[v].s;
      m.cellScalars[c] = float(s / 4);
    }
  }
  return m;
}

TEST_P(SimdPaths, EveryPathGivesTheScalarImage) {
  const PathCase c = GetParam();
  const TetMesh mesh = scene(c.cellData);
  const Bounds b = mesh.bounds();
  const double lo = mesh.scalarMin, hi = mesh.scalarMax, d = hi - lo;
  // A smooth TF with many control points (cells cross them: split segments)
  // and one with steps and dense opacity (thick segments: the closed forms).
  TransferFunction smooth = defaultTransferFunction(lo, hi, b.diagonal());
  smooth.unitDistance = b.diagonal() / 30;
  TransferFunction steps;
  steps.colors = {{lo, 1, 0, 0}, {lo + 0.4 * d, 1, 0, 0}, {lo + 0.4 * d, 0, 0, 1}, {hi, 0, 1, 0}};
  steps.opacity = {{lo, 0.2}, {lo + 0.6 * d, 0.2}, {lo + 0.6 * d, 1.0}, {hi, 1.0}};
  steps.unitDistance = b.diagonal() / 400;
  const std::vector<std::pair<const char*, Camera>> cams = {
      {"+x orthographic", presetCamera("+x", b, true)}, {"iso perspective", presetCamera("iso", b, false)},
      {"inside", test::insideCamera(b)}};
  for (const TransferFunction* tf : {&smooth, &steps})
    for (const auto& [name, cam] : cams) {
      RenderOptions o;
      o.width = 71, o.height = 53;  // spans of every length
      o.threads = 1;
      o.simd = SimdPath::Scalar;
      const Image want = Renderer(mesh, o).render(cam, *tf);
      o.simd = c.path;
      const Image got = Renderer(mesh, o).render(cam, *tf);
      ASSERT_EQ(got.rgba.size(), want.rgba.size());
      size_t differ = 0;
      for (size_t i = 0; i < got.rgba.size(); ++i) differ += std::memcmp(&got.rgba[i], &want.rgba[i], sizeof(float)) != 0;
      double opaque = 0;
      for (size_t i = 3; i < want.rgba.size(); i += 4) opaque += want.rgba[i];
      EXPECT_GT(opaque, 10.0) << name << ": the reference image is nearly blank (a test that cannot fail)";
      EXPECT_EQ(differ, 0u) << name << (tf == &steps ? ", step TF" : ", smooth TF") << ": " << differ
                            << " channels differ from the scalar path";
    }
}

INSTANTIATE_TEST_SUITE_P(AvailableOnThisCpu, SimdPaths, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<PathCase>& i) {
                           return std::string(simdPathName(i.param.path)) + (i.param.cellData ? "_cell_data" : "_point_data");
                         });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SimdPaths);

TEST(SimdPathNames, ParseAndRefuse) {
  for (SimdPath p : {SimdPath::Auto, SimdPath::Scalar, SimdPath::SSE2, SimdPath::AVX2, SimdPath::AVX512})
    EXPECT_EQ(parseSimdPath(simdPathName(p)), p);
  EXPECT_THROW(parseSimdPath("neon"), InputError);
  const auto have = availableSimdPaths();
  ASSERT_FALSE(have.empty());
  EXPECT_EQ(have.front(), SimdPath::Scalar);
  EXPECT_NE(resolveSimdPath(SimdPath::Auto), SimdPath::Auto);
  for (SimdPath p : {SimdPath::SSE2, SimdPath::AVX2, SimdPath::AVX512})
    if (std::find(have.begin(), have.end(), p) == have.end()) {
      try {
        resolveSimdPath(p);
        ADD_FAILURE() << simdPathName(p) << " resolved on a CPU without it";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("available: scalar"), std::string::npos) << e.what();
      }
    }
}

}  // namespace
