// --surface end to end against closed forms: a transparent volume shows a
// surface's shaded colour exactly (a face seen head-on under the headlight
// is ambient + diffuse = 1 times its colour), an opaque surface in front of
// the whole mesh hides it, a semi-transparent one is its colour times its
// opacity, and bad specs are errors naming the flag or the file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <fstream>
#include <sstream>

#include "tetvr/image.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

struct CliRun {
  int code;
  std::string out;
};

CliRun run(const std::string& args) {
  static int calls = 0;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const std::string log = test::outputPath("surface_cli." + std::string(info->name()) + "." + std::to_string(++calls) + ".log");
  const int st = std::system((std::string(TETVR_CLI) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), ss.str()};
}

std::string write(const std::string& name, const std::string& text) {
  const std::string p = test::outputPath(name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// The unit cube as its six Kuhn tetrahedra, point field x (legacy VTK).
std::string cubeMesh() {
  std::ostringstream s;
  s << "# vtk DataFile Version 3.0\ncube\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n";
  for (int i = 0; i < 8; ++i) s << (i & 1) << " " << ((i >> 1) & 1) << " " << ((i >> 2) & 1) << "\n";
  s << "CELLS 6 30\n4 0 1 3 7\n4 0 1 5 7\n4 0 2 3 7\n4 0 2 6 7\n4 0 4 5 7\n4 0 4 6 7\n";
  s << "CELL_TYPES 6\n10\n10\n10\n10\n10\n10\nPOINT_DATA 8\nSCALARS x double 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i < 8; ++i) s << (i & 1) << "\n";
  return write("surface_cube.vtk", s.str());
}

const char* kClearTf = R"({"colors": [[0, 1, 1, 1], [1, 1, 1, 1]], "opacity": [[0, 0], [1, 0]]})";
const char* kFogTf = R"({"colors": [[0, 0, 1, 0], [1, 0, 1, 0]], "opacity": [[0, 1], [1, 1]], "unit_distance": 1})";

const float* px(const Image& img, int x, int y) { return &img.rgba[4 * (size_t(y) * size_t(img.width) + size_t(x))]; }

}  // namespace

// x = 0.5 in a transparent cube, seen along -x: the square's pixels are the
// isosurface's colour exactly, the rest empty; at opacity 0.4 its colour
// times 0.4 (premultiplied).
TEST(SurfaceCli, IsosurfaceInAClearVolumeIsItsHeadOnColour) {
  const std::string mesh = cubeMesh(), tf = write("surface_clear_tf.json", kClearTf);
  for (const char* opacity : {"1", "0.4"}) {
    const std::string raw = test::outputPath(std::string("surface_iso_") + opacity + ".npy");
    const CliRun r = run("render " + mesh + " --tf " + tf + " --view +x --parallel --size 32x32 --surface 'iso:x=0.5:#ff8000'" +
                      " --surface-opacity " + opacity + " --raw " + raw + " --out '' --no-table --threads 2");
    ASSERT_EQ(r.code, 0) << r.out;
    const Image img = readNpy(raw);
    const float a = std::stof(opacity);
    const float* c = px(img, 16, 16);
    EXPECT_NEAR(c[0], 1.0f * a, 1e-6) << opacity;
    EXPECT_NEAR(c[1], float(0x80) / 255 * a, 1e-6);
    EXPECT_NEAR(c[2], 0.0f, 1e-6);
    EXPECT_NEAR(c[3], a, 1e-6);
    const float* corner = px(img, 0, 0);
    EXPECT_EQ(corner[3], 0.0f);
  }
}

// An opaque square in front of the whole cube (a .obj), facing the camera:
// every pixel it covers is its colour, whatever the fog behind it; without
// it the fog shows.
TEST(SurfaceCli, OpaqueFileSurfaceHidesTheVolumeBehind) {
  const std::string mesh = cubeMesh(), tf = write("surface_fog_tf.json", kFogTf);
  const std::string wall = write("surface_wall.obj", "v 2 -5 -5\nv 2 5 -5\nv 2 5 5\nv 2 -5 5\nf 1 2 3 4\n");
  const std::string raw = test::outputPath("surface_wall.npy"), bare = test::outputPath("surface_bare.npy");
  CliRun r = run("render " + mesh + " --tf " + tf + " --view +x --parallel --size 24x24 --surface " + wall +
              ":blue --raw " + raw + " --out '' --no-table");
  ASSERT_EQ(r.code, 0) << r.out;
  r = run("render " + mesh + " --tf " + tf + " --view +x --parallel --size 24x24 --raw " + bare + " --out '' --no-table");
  ASSERT_EQ(r.code, 0) << r.out;
  const Image img = readNpy(raw), fog = readNpy(bare);
  const float blue[3] = {0.2f, 0.35f, 0.9f};  // docs/surfaces.md's "blue"
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x) {
      const float* c = px(img, x, y);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], blue[k], 1e-6) << x << "," << y;
      ASSERT_EQ(c[3], 1.0f);
    }
  EXPECT_GT(px(fog, 12, 12)[1], 0.5f);  // the fog is there without the wall
}

// The cube's boundary seen through at opacity 0.5 with a clear volume: each
// ray through the cube meets it twice (in and out), so the pixel is the
// colour over itself: c a + (1 - a) c a, alpha 1 - (1 - a)^2.
TEST(SurfaceCli, SemiTransparentBoundaryIsMetTwicePerRay) {
  const std::string mesh = cubeMesh(), tf = write("surface_clear_tf.json", kClearTf);
  const std::string raw = test::outputPath("surface_glass.npy");
  const CliRun r = run("render " + mesh + " --tf " + tf + " --view +x --parallel --size 32x32 --surface boundary:white" +
                    " --surface-opacity 0.5 --raw " + raw + " --out '' --no-table");
  ASSERT_EQ(r.code, 0) << r.out;
  const Image img = readNpy(raw);
  const float* c = px(img, 16, 16);
  EXPECT_NEAR(c[3], 0.75f, 1e-6);
  EXPECT_NEAR(c[0], 0.5f + 0.5f * 0.5f, 1e-6);
}

TEST(SurfaceCli, BadSpecsAreErrorsNamingTheFlagOrFile) {
  const std::string mesh = cubeMesh();
  struct Case {
    std::string args, want;
  } cases[] = {
      {"--surface iso:x", "--surface 'iso:x'"},
      {"--surface iso:x=0..1", "one value"},
      {"--surface boundary:x=abc", "not a finite number"},
      {"--surface boundary:x=1..0", "low end"},
      {"--surface iso:nope=1", "nope"},
      {"--surface " + test::outputPath("surface_missing.stl"), "surface_missing.stl"},
      {"--surface " + write("surface_bad.ply", "ply\n"), "surface_bad.ply"},
      {"--surface boundary --surface-opacity 0.5,0.5", "2 values for 1 surfaces"},
      {"--surface boundary --surface-opacity 0", "(0, 1]"},
      {"--surface-opacity 0.5", "without --surface"},
  };
  for (const auto& c : cases) {
    const CliRun r = run("render " + mesh + " --size 8x8 --out '' --no-table " + c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_NE(r.out.find(c.want), std::string::npos) << c.args << ": " << r.out;
    EXPECT_EQ(r.out.find("terminate"), std::string::npos) << r.out;
  }
}
