// Real and generated meshes against the float64 reference integrator
// (tests/reference): max abs error <= 5e-5 and PSNR >= 100 dB, including a
// non-convex mesh with holes and a camera inside the mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "reference/reference_integrator.hpp"
#include "scenes.hpp"
#include "tetvr/generate.hpp"
#include "tetvr/renderer.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

Image renderWith(const TetMesh& mesh, const Camera& cam, const TransferFunction& tf, int W, int H, int regions = 16) {
  RenderOptions o;
  o.width = W, o.height = H, o.regions = regions;
  o.earlyTermination = 1.0;
  Renderer r(mesh, o);
  return r.render(cam, tf);
}

// A TF with several control points inside the range, so segments cross them.
TransferFunction bumpyTf(double lo, double hi, double diag, double opacityScale = 1.0) {
  TransferFunction tf = defaultTransferFunction(lo, hi, diag);
  double w = hi - lo;
  tf.opacity = {{lo, 0.0}, {lo + 0.3 * w, 0.15 * opacityScale}, {lo + 0.45 * w, 0.9 * opacityScale},
                {lo + 0.55 * w, 0.2 * opacityScale}, {hi, 0.6 * opacityScale}};
  tf.unitDistance = diag / 6.0;
  return tf;
}

void compare(const std::string& name, const TetMesh& mesh, const Camera& cam, const TransferFunction& tf, int W, int H) {
  Image got = renderWith(mesh, cam, tf, W, H);
  Image want = test::referenceRender(mesh, cam, tf, W, H);
  double cover = 0;
  for (size_t i = 3; i < want.rgba.size(); i += 4) cover += want.rgba[i] > 0.01;
  EXPECT_GT(cover, 0.05 * W * H) << name << ": the scene should cover the image";
  auto d = test::expectImagesClose(got, want, name, 5e-5, 100.0);  // measured: within 2.2e-5 (SLAC pillbox)
  std::cout << name << ": max " << d.maxAbs << ", mean " << d.meanAbs << ", PSNR " << d.psnr << " dB\n";
}

struct WingScene {
  TetMesh mesh = generateWing(20000);
  Bounds bounds = mesh.bounds();
  TransferFunction tf = bumpyTf(mesh.scalarMin, mesh.scalarMax, bounds.diagonal());
};

}  // namespace

TEST(Reference, VtkPostSmall) {
  TetMesh m = loadTetMesh(test::dataPath("vtk_post_small/post.vtk"), {});
  Bounds b = m.bounds();
  auto tf = bumpyTf(m.scalarMin, m.scalarMax, b.diagonal());
  compare("post.iso.persp", m, presetCamera("iso", b, false), tf, 96, 80);
  compare("post.+x.ortho", m, presetCamera("+x", b, true), tf, 80, 80);
  compare("post.-z.persp", m, presetCamera("-z", b, false), tf, 80, 96);
}

TEST(Reference, SlacPillbox) {
  // A thin slice of an accelerator cavity: look at its broad side.
  TetMesh m = loadTetMesh(test::dataPath("slac_pillbox/slac_pillbox_tets.vtk"), {"htmag", false});
  Bounds b = m.bounds();
  auto tf = bumpyTf(m.scalarMin, m.scalarMax, b.diagonal());
  double lo = m.scalarMin, w = m.scalarMax - m.scalarMin;
  tf.opacity = {{lo, 0.4}, {lo + 0.05 * w, 0.8}, {lo + 0.3 * w, 0.3}, {lo + w, 1.0}};
  tf.unitDistance = 0.004;
  Camera c;
  c.focalPoint = b.center();
  c.viewUp = Vec3(0, 0, 1);
  c.position = b.center() + Vec3(1, 0, 0);
  c.parallel = true;
  c.parallelScale = 0.7;
  compare("slac.+x.ortho", m, c, tf, 24, 256);
  c.parallel = false;
  c.position = b.center() + Vec3(2.0, 0.3, 0.2);
  c.viewAngle = 45;
  compare("slac.oblique.persp", m, c, tf, 48, 200);
}

TEST(Reference, GeneratedWingNonConvexWithHoles) {
  WingScene w;
  TetMesh& m = w.mesh;
  const Bounds& b = w.bounds;
  const TransferFunction& tf = w.tf;
  Camera zoomed = presetCamera("iso", b, false);
  zoomed.focalPoint = Vec3(0.5, 0.8, 0.0);
  zoomed.zoom(3.0);
  compare("wing.zoom.persp", m, zoomed, tf, 96, 96);
  compare("wing.+z.ortho", m, presetCamera("+z", b, true), tf, 96, 72);
}

TEST(Reference, CameraInsideTheMesh) {
  WingScene w;
  TetMesh& m = w.mesh;
  const TransferFunction& tf = w.tf;
  Camera c;
  c.position = Vec3(-1.0, 0.9, 0.35);  // in the flow, ahead of the wing
  c.focalPoint = Vec3(0.6, 0.7, -0.1);
  c.viewUp = Vec3(0, 0, 1);
  c.viewAngle = 60;
  compare("wing.inside.persp", m, c, tf, 96, 96);
  // Orthographic, the camera plane cutting through the mesh.
  Camera o = c;
  o.parallel = true;
  o.parallelScale = 0.8;
  compare("wing.inside.ortho", m, o, tf, 96, 96);
}

TEST(Reference, ShuffledCellsGiveTheSameImage) {
  WingScene w;
  TetMesh& m = w.mesh;
  const Bounds& b = w.bounds;
  const TransferFunction& tf = w.tf;
  Camera cam = presetCamera("+x", b, true);
  Image a = renderWith(m, cam, tf, 128, 128);
  std::mt19937 rng(3);
  std::shuffle(m.cells.begin(), m.cells.end(), rng);
  for (auto& c : m.cells) {  // rotate the vertex order too, keeping the orientation
    std::rotate(c.v, c.v + 1, c.v + 3);
  }
  Image s = renderWith(m, cam, tf, 128, 128);
  test::expectImagesClose(s, a, "wing.shuffled", 1e-6, 0);
}

// Cell data: each cell's value constant over it (the integral is then exact
// on every segment), through the plain and the near-plane-clipped paths.
class CellData : public ::testing::TestWithParam<const char*> {};

TEST_P(CellData, MatchesTheReference) {
  TetMesh m = generateWing(20000);
  m.cellScalars.resize(m.cells.size());
  for (size_t c = 0; c < m.cells.size(); ++c) {
    double s = 0;
    for (uint32_t v : m.cells[c].v) s += m.nodes[v].s / 4.0;
    m.cellScalars[c] = float(s);
  }
  Bounds b = m.bounds();
  auto tf = bumpyTf(m.scalarMin, m.scalarMax, b.diagonal());
  const std::string view = GetParam();
  const Camera cam = view == "inside" ? test::insideCamera(b) : presetCamera(view == "ortho" ? "+x" : "iso", b, view == "ortho");
  Image got = renderWith(m, cam, tf, 72, 64);
  Image want = test::referenceRender(m, cam, tf, 72, 64);
  auto d = test::expectImagesClose(got, want, std::string("cells.") + view, 1e-4, 80.0);
  std::cout << "cell data " << view << ": max " << d.maxAbs << ", PSNR " << d.psnr << " dB\n";
  // Constant per cell is not the same picture as the point data.
  Image points = renderWith(generateWing(20000), cam, tf, 72, 64);
  EXPECT_GT(diffImages(got, points).maxAbs, 1e-3);
}
INSTANTIATE_TEST_SUITE_P(Views, CellData, ::testing::Values("persp", "ortho", "inside"));

// Step transfer functions: two control points at one scalar (a discrete
// colour map, a hand-made opacity step), inside the range and at its ends.
// Each side of a step takes its own value (the pre-integrator splits at the
// step; the reference splits its samples there), within 1e-5.
struct StepCase {
  const char* name;
  // Opacity and colour points over [0, 1] of the field's range.
  std::vector<std::array<double, 2>> opacity;
  std::vector<std::array<double, 4>> colors;
};

void PrintTo(const StepCase& c, std::ostream* os) { *os << c.name; }

class StepTf : public ::testing::TestWithParam<StepCase> {};

TEST_P(StepTf, MatchesTheReference) {
  const StepCase& c = GetParam();
  TetMesh m = generateWing(20000);
  const Bounds b = m.bounds();
  const double lo = m.scalarMin, w = m.scalarMax - m.scalarMin;
  TransferFunction tf;
  for (auto o : c.opacity) tf.opacity.push_back({lo + o[0] * w, o[1]});
  for (auto k : c.colors) tf.colors.push_back({lo + k[0] * w, k[1], k[2], k[3]});
  tf.unitDistance = b.diagonal() / 6.0;
  for (const char* view : {"iso", "+x"}) {
    const Camera cam = presetCamera(view, b, view[0] == '+');
    Image got = renderWith(m, cam, tf, 72, 64);
    Image want = test::referenceRender(m, cam, tf, 72, 64);
    double cover = 0;
    for (size_t i = 3; i < want.rgba.size(); i += 4) cover += want.rgba[i] > 0.01;
    EXPECT_GT(cover, 0.02 * 72 * 64) << c.name << " " << view << ": the step should show";
    auto d = test::expectImagesClose(got, want, std::string("step.") + c.name + "." + view, 1e-5, 0);
    std::cout << "step " << c.name << " " << view << ": max " << d.maxAbs << ", PSNR " << d.psnr << " dB\n";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Steps, StepTf,
    ::testing::Values(
        StepCase{"opacity_inside", {{0, 0.05}, {0.5, 0.05}, {0.5, 0.8}, {1, 0.8}}, {{0, 0.2, 0.4, 0.9}, {1, 0.9, 0.8, 0.2}}},
        StepCase{"colour_inside", {{0, 0.1}, {1, 0.7}}, {{0, 0.1, 0.2, 0.9}, {0.4, 0.1, 0.2, 0.9}, {0.4, 0.95, 0.3, 0.1}, {1, 0.9, 0.9, 0.1}}},
        StepCase{"opacity_at_start", {{0, 0.0}, {0, 0.6}, {1, 0.6}}, {{0, 0.3, 0.6, 0.9}, {1, 0.9, 0.4, 0.1}}},
        StepCase{"opacity_at_end", {{0, 0.3}, {1, 0.3}, {1, 0.0}}, {{0, 0.3, 0.6, 0.9}, {1, 0.9, 0.4, 0.1}}},
        StepCase{"two_steps", {{0, 0.0}, {0.3, 0.0}, {0.3, 0.5}, {0.7, 0.5}, {0.7, 0.05}, {1, 0.05}},
                 {{0, 1, 0, 0}, {0.3, 1, 0, 0}, {0.3, 0, 1, 0}, {0.7, 0, 1, 0}, {0.7, 0, 0, 1}, {1, 0, 0, 1}}}),
    [](const auto& p) { return std::string(p.param.name); });
