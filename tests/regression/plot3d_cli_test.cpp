// PLOT3D through the CLI: `tetvr render bluntfinxyz.bin --q bluntfinq.bin`
// against an independent reference, the same hexahedra written here as a
// legacy VTK file from the bytes of the PLOT3D files (decoded by this test,
// not by the reader), rendered by the same CLI; `tetvr info` lists the grid;
// bad files fail cleanly.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "tetvr/image.hpp"
#include "test_util.hpp"

namespace {

const std::string kBluntFin = std::string(TETVR_SHARE) + "/data/bluntfin/";

struct Run {
  int code;
  std::string out;
};

Run run(const std::string& args) {
  static int calls = 0;
  const std::string log = tetvr::test::outputPath("plot3d_cli." + std::to_string(++calls) + ".log");
  const int st = std::system((std::string(TETVR_CLI) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), ss.str()};
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

float beFloat(const std::string& b, size_t at) {
  const uint32_t w = (uint32_t(uint8_t(b[at])) << 24) | (uint32_t(uint8_t(b[at + 1])) << 16) |
                     (uint32_t(uint8_t(b[at + 2])) << 8) | uint32_t(uint8_t(b[at + 3]));
  float f;
  std::memcpy(&f, &w, 4);
  return f;
}

// The Blunt Fin (one 40x32x32 grid, big-endian float32, no record markers:
// its PROVENANCE.md) as ASCII legacy VTK hexahedra with the density.
std::string bluntFinHexVtk() {
  const std::string xb = slurp(kBluntFin + "bluntfinxyz.bin"), qb = slurp(kBluntFin + "bluntfinq.bin");
  const int ni = 40, nj = 32, nk = 32, n = ni * nj * nk;
  std::ostringstream o;
  o.precision(9);  // float round trip
  o << "# vtk DataFile Version 3.0\nBlunt Fin hexahedra\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << n << " float\n";
  for (int p = 0; p < n; ++p)
    o << beFloat(xb, size_t(12 + 4 * p)) << ' ' << beFloat(xb, size_t(12 + 4 * (n + p))) << ' '
      << beFloat(xb, size_t(12 + 4 * (2 * n + p))) << '\n';
  const int cells = (ni - 1) * (nj - 1) * (nk - 1);
  o << "CELLS " << cells << ' ' << 9 * cells << '\n';
  auto id = [&](int i, int j, int k) { return i + ni * (j + nj * k); };
  for (int k = 0; k < nk - 1; ++k)
    for (int j = 0; j < nj - 1; ++j)
      for (int i = 0; i < ni - 1; ++i)
        o << "8 " << id(i, j, k) << ' ' << id(i + 1, j, k) << ' ' << id(i + 1, j + 1, k) << ' ' << id(i, j + 1, k) << ' '
          << id(i, j, k + 1) << ' ' << id(i + 1, j, k + 1) << ' ' << id(i + 1, j + 1, k + 1) << ' ' << id(i, j + 1, k + 1)
          << '\n';
  o << "CELL_TYPES " << cells << '\n';
  for (int c = 0; c < cells; ++c) o << "12\n";
  o << "POINT_DATA " << n << "\nSCALARS density float 1\nLOOKUP_TABLE default\n";
  for (int p = 0; p < n; ++p) o << beFloat(qb, size_t(28 + 4 * p)) << '\n';
  return o.str();
}

}  // namespace

TEST(Plot3dCli, RenderMatchesHexahedraWrittenIndependently) {
  const std::string ref = tetvr::test::outputPath("bluntfin_hex.vtk");
  std::ofstream(ref, std::ios::binary) << bluntFinHexVtk();
  const std::string a = tetvr::test::outputPath("p3d_direct.npy"), b = tetvr::test::outputPath("p3d_ref.npy");
  const std::string common = " --tf " + std::string(TETVR_SHARE) + "/bluntfin_tf.json --camera " + std::string(TETVR_SHARE) +
                             "/bluntfin_camera.json --size 160x100 --out '' --no-table --raw ";
  auto r1 = run("render " + kBluntFin + "bluntfinxyz.bin --q " + kBluntFin + "bluntfinq.bin --field density" + common + a);
  ASSERT_EQ(r1.code, 0) << r1.out;
  auto r2 = run("render " + ref + " --field density" + common + b);
  ASSERT_EQ(r2.code, 0) << r2.out;
  auto d = run("diff " + a + " " + b + " --max-error 1e-5");
  EXPECT_EQ(d.code, 0) << d.out;
  // The image is not empty: the TF shows the bow shock.
  const tetvr::Image img = tetvr::readNpy(a);
  double alpha = 0;
  for (size_t i = 3; i < img.rgba.size(); i += 4) alpha += img.rgba[i];
  EXPECT_GT(alpha / double(img.width * img.height), 0.05);
}

TEST(Plot3dCli, InfoListsTheGridAndFields) {
  auto r = run("info " + kBluntFin + "bluntfinxyz.bin --q " + kBluntFin + "bluntfinq.bin");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* want : {"PLOT3D: 1 grid (single-grid file), 3D, single precision, no IBLANK, big-endian",
                           "grid 1: 40 x 32 x 32 points, 37479 cells", "fsmach 2.95", "484 trailing bytes",
                           "hexahedron (12): 37479", "point field 'Density'", "point field 'VelocityMagnitude'",
                           "point field 'StagnationEnergy'", "point field 'Pressure'", "point field 'Momentum' (3"})
    EXPECT_NE(r.out.find(want), std::string::npos) << want << "\n" << r.out;
}

TEST(Plot3dCli, BadSolutionFailsCleanly) {
  const std::string q = slurp(kBluntFin + "bluntfinq.bin");
  const std::string cut = tetvr::test::outputPath("bluntfin_cut.q");
  std::ofstream(cut, std::ios::binary) << q.substr(0, 5000);
  auto r = run("render " + kBluntFin + "bluntfinxyz.bin --q " + cut + " --size 8x8 --out '' --no-table");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(cut + ": byte "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("truncated"), std::string::npos) << r.out;
  auto i = run("info " + kBluntFin + "bluntfinq.bin --q " + kBluntFin + "bluntfinxyz.bin");  // swapped
  EXPECT_NE(i.code, 0) << i.out;
  EXPECT_EQ(i.out.find("Segmentation"), std::string::npos) << i.out;
}
