// The PLOT3D reader on the Blunt Fin (its values checked against the file's
// bytes decoded here), on small files written here in every layout VTK
// detects (byte order, record markers, multi-grid, 2D, precision, IBLANK,
// gfortran sub-records), and on malformed files (each an InputError naming
// the file and a byte offset, never a crash or a huge allocation).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "tetvr/mesh.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

const std::string kBluntFin = std::string(TETVR_SHARE) + "/data/bluntfin/";

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string writeFile(const std::string& name, const std::string& bytes) {
  std::string p = test::outputPath(name);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

// The many cut files on /dev/shm where it is writable (on disk they cost a minute).
struct ScratchDir {
  std::string path;
  ScratchDir() {
    const std::string shm = "/dev/shm/tetvr_plot3d_test_" + std::to_string(::getpid());
    std::error_code ec;
    std::filesystem::create_directories(shm, ec);
    if (!ec) path = shm;
  }
  ~ScratchDir() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};
std::string writeScratch(const std::string& name, const std::string& bytes) {
  static const ScratchDir dir;
  if (dir.path.empty()) return writeFile(name, bytes);
  const std::string p = dir.path + "/" + name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

// A PLOT3D writer for the tests: payloads of numbers, wrapped in Fortran
// records or not; a record may be split into gfortran sub-records.
struct Writer {
  bool big = true, markers = false, dbl = false;
  std::string out;

  std::string word(uint32_t w) const {
    std::string s(4, '\0');
    for (int b = 0; b < 4; ++b) s[size_t(b)] = char(big ? (w >> (24 - 8 * b)) & 0xff : (w >> (8 * b)) & 0xff);
    return s;
  }
  std::string i32(int32_t v) const { return word(uint32_t(v)); }
  std::string real(double v) const {
    if (!dbl) {
      float f = float(v);
      uint32_t w;
      std::memcpy(&w, &f, 4);
      return word(w);
    }
    uint64_t w;
    std::memcpy(&w, &v, 8);
    return big ? word(uint32_t(w >> 32)) + word(uint32_t(w)) : word(uint32_t(w)) + word(uint32_t(w >> 32));
  }
  // Emits a record; `split` > 0 cuts it into two sub-records after that many bytes.
  void record(const std::string& payload, size_t split = 0) {
    if (!markers) {
      out += payload;
      return;
    }
    if (split == 0 || split >= payload.size()) {
      out += i32(int32_t(payload.size())) + payload + i32(int32_t(payload.size()));
      return;
    }
    const std::string a = payload.substr(0, split), b = payload.substr(split);
    out += i32(-int32_t(a.size())) + a + i32(-int32_t(a.size()));
    out += i32(int32_t(b.size())) + b + i32(-int32_t(b.size()));
  }
};

// The test grids: point (i, j, k) of grid g, and its solution.
struct Dims {
  int n[3];
  int points() const { return n[0] * n[1] * n[2]; }
};
double coordX(int g, int i, int j, int) { return i + 10.0 * g + 0.25 * j; }
double coordY(int, int i, int j, int) { return j + 0.5 * i; }
double coordZ(int, int, int j, int k) { return 1.5 * k + 0.125 * j; }
double rho(int g, int i, int j, int k) { return 1 + 0.5 * i + 0.25 * j + 0.125 * k + g; }
double mom(int c, int i, int j, int k) { return c == 0 ? 0.5 * i : c == 1 ? 0.25 * j : -0.5 * k - 0.25; }
double energy(int, int i, int j, int k) { return 10.0 + i + j + k; }
// Grid 1's first point is blanked (0); other values that are not 0 keep a cell.
int blank(int g, int i, int j, int k) {
  if (g == 1 && i == 0 && j == 0 && k == 0) return 0;
  if (g == 0 && i == 2) return 2;
  if (g == 1 && k == 3) return -1;
  return 1;
}

struct Layout {
  bool big, markers, dbl, iblank, multi;
  std::string name() const {
    return std::string(big ? "be" : "le") + (markers ? "_fortran" : "_c") + (dbl ? "_f64" : "_f32") +
           (iblank ? "_iblank" : "") + (multi ? "_multi" : "_single");
  }
};

std::vector<Dims> gridsOf(const Layout& l) {
  if (l.multi) return {{{3, 2, 2}}, {{2, 3, 4}}};
  return {{{3, 2, 2}}};
}

std::string xyzFile(const Layout& l, size_t split = 0) {
  Writer w{l.big, l.markers, l.dbl, {}};
  auto grids = gridsOf(l);
  if (l.multi) w.record(w.i32(int32_t(grids.size())));
  std::string dims;
  for (auto& d : grids)
    for (int a = 0; a < 3; ++a) dims += w.i32(d.n[a]);
  w.record(dims);
  for (size_t g = 0; g < grids.size(); ++g) {
    std::string p;
    const Dims& d = grids[g];
    for (auto* f : {coordX, coordY, coordZ})
      for (int k = 0; k < d.n[2]; ++k)
        for (int j = 0; j < d.n[1]; ++j)
          for (int i = 0; i < d.n[0]; ++i) p += w.real(f(int(g), i, j, k));
    if (l.iblank)
      for (int k = 0; k < d.n[2]; ++k)
        for (int j = 0; j < d.n[1]; ++j)
          for (int i = 0; i < d.n[0]; ++i) p += w.i32(blank(int(g), i, j, k));
    w.record(p, split);
  }
  return w.out;
}

std::string qFile(const Layout& l) {
  Writer w{l.big, l.markers, l.dbl, {}};
  auto grids = gridsOf(l);
  if (l.multi) w.record(w.i32(int32_t(grids.size())));
  std::string dims;
  for (auto& d : grids)
    for (int a = 0; a < 3; ++a) dims += w.i32(d.n[a]);
  w.record(dims);
  for (size_t g = 0; g < grids.size(); ++g) {
    w.record(w.real(0.5 + double(g)) + w.real(1.0) + w.real(1000.0) + w.real(2.5));
    std::string p;
    const Dims& d = grids[g];
    auto each = [&](auto&& f) {
      for (int k = 0; k < d.n[2]; ++k)
        for (int j = 0; j < d.n[1]; ++j)
          for (int i = 0; i < d.n[0]; ++i) p += w.real(f(i, j, k));
    };
    each([&](int i, int j, int k) { return rho(int(g), i, j, k); });
    for (int c = 0; c < 3; ++c) each([&](int i, int j, int k) { return mom(c, i, j, k); });
    each([&](int i, int j, int k) { return energy(int(g), i, j, k); });
    w.record(p);
  }
  return w.out;
}

const DataArray& array(const std::vector<DataArray>& set, const std::string& name) {
  for (auto& a : set)
    if (a.name == name) return a;
  throw std::runtime_error("no array " + name);
}

// Expects an InputError naming `path`, a byte offset and `what`.
template <class F>
void expectBad(F&& read, const std::string& path, const std::string& what) {
  try {
    read();
    ADD_FAILURE() << path << ": expected an error containing '" << what << "'";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(": byte "), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

class Plot3dLayouts : public testing::TestWithParam<Layout> {};

std::vector<Layout> allLayouts() {
  std::vector<Layout> v;
  for (bool big : {true, false})
    for (bool markers : {false, true})
      for (bool dbl : {false, true})
        for (bool iblank : {false, true})
          for (bool multi : {false, true}) v.push_back({big, markers, dbl, iblank, multi});
  return v;
}

}  // namespace

TEST(Plot3dReader, BluntFinAsHexahedra) {
  const std::string xyz = kBluntFin + "bluntfinxyz.bin", q = kBluntFin + "bluntfinq.bin";
  Plot3dInfo info;
  UnstructuredGrid g = readPlot3d(xyz, q, {}, &info);
  ASSERT_NO_THROW(g.validate());
  ASSERT_EQ(info.grids.size(), 1u);
  EXPECT_EQ(info.grids[0].dims[0], 40);
  EXPECT_EQ(info.grids[0].dims[1], 32);
  EXPECT_EQ(info.grids[0].dims[2], 32);
  EXPECT_TRUE(info.bigEndian);
  EXPECT_FALSE(info.recordMarkers);
  EXPECT_FALSE(info.multiGrid);
  EXPECT_FALSE(info.doublePrecision);
  EXPECT_FALSE(info.iblank);
  EXPECT_EQ(info.dimensions, 3);
  EXPECT_EQ(info.qTrailingBytes, 484u);  // zeros after the solution, ignored as VTK does
  EXPECT_NEAR(info.grids[0].fsmach, 2.95, 1e-6);
  EXPECT_NEAR(info.grids[0].re, 2.1e6, 1);
  EXPECT_NEAR(info.grids[0].time, 1.3911, 1e-6);
  EXPECT_EQ(g.pointCount(), 40960u);
  ASSERT_EQ(g.cellCount(), 37479u);  // 39 x 31 x 31
  for (auto t : g.types) ASSERT_EQ(t, uint8_t(CellType::Hexahedron));
  // VTK's node order, i fastest: the first cell and the last.
  const std::vector<int64_t> first(g.connectivity.begin(), g.connectivity.begin() + 8);
  EXPECT_EQ(first, (std::vector<int64_t>{0, 1, 41, 40, 1280, 1281, 1321, 1320}));
  EXPECT_EQ(g.connectivity[g.connectivity.size() - 2], 40960 - 1);  // cell (38, 30, 30): node (39, 31, 31)
  EXPECT_EQ(g.connectivity.back(), 40960 - 2);                       // and its last, (38, 31, 31)
  for (const char* n : {"Density", "Momentum", "StagnationEnergy", "Pressure", "Temperature", "Velocity", "VelocityMagnitude"})
    EXPECT_NO_THROW(array(g.pointData, n)) << n;
  EXPECT_TRUE(g.cellData.empty());
  // The values against the file's bytes, decoded here: big-endian float32
  // after 12 bytes (XYZ) and 28 bytes (Q), one block per component.
  const std::string xb = slurp(xyz), qb = slurp(q);
  auto be = [](const std::string& b, size_t at) {
    uint32_t w = (uint32_t(uint8_t(b[at])) << 24) | (uint32_t(uint8_t(b[at + 1])) << 16) |
                 (uint32_t(uint8_t(b[at + 2])) << 8) | uint32_t(uint8_t(b[at + 3]));
    float f;
    std::memcpy(&f, &w, 4);
    return double(f);
  };
  const size_t n = 40960;
  const auto& dens = array(g.pointData, "Density").values;
  const auto& pres = array(g.pointData, "Pressure").values;
  const auto& vmag = array(g.pointData, "VelocityMagnitude").values;
  const auto& temp = array(g.pointData, "Temperature").values;
  for (size_t p : {size_t(0), size_t(1), size_t(777), size_t(20000), n - 1}) {
    for (size_t c = 0; c < 3; ++c) EXPECT_EQ(g.points[3 * p + c], be(xb, 12 + 4 * (c * n + p)));
    const double r = be(qb, 28 + 4 * p), e = be(qb, 28 + 4 * (4 * n + p));
    double m2 = 0;
    for (size_t c = 0; c < 3; ++c) m2 += be(qb, 28 + 4 * ((1 + c) * n + p)) * be(qb, 28 + 4 * ((1 + c) * n + p));
    EXPECT_EQ(dens[p], r);
    EXPECT_NEAR(pres[p], 0.4 * (e - 0.5 * m2 / r), 1e-12 * std::fabs(e));
    EXPECT_NEAR(vmag[p], std::sqrt(m2) / r, 1e-12);
    EXPECT_NEAR(temp[p], pres[p] / r, 1e-12);
  }
  // The grid alone (readMesh by extension): the same cells, no fields.
  UnstructuredGrid alone = readMesh(xyz);
  EXPECT_EQ(alone.connectivity, g.connectivity);
  EXPECT_TRUE(alone.pointData.empty());
}

TEST(Plot3dReader, OldLowercaseFieldNamesStillWork) {
  const std::string xyz = kBluntFin + "bluntfinxyz.bin", q = kBluntFin + "bluntfinq.bin";
  UnstructuredGrid g = readPlot3d(xyz, q);
  TetrahedralizeReport r;
  tetrahedralize(g, {"density", false}, &r);
  EXPECT_EQ(r.field, "Density");
  tetrahedralize(g, {"velocity_magnitude", false}, &r);
  EXPECT_EQ(r.field, "VelocityMagnitude");
  tetrahedralize(g, {"stagnation_energy", false}, &r);
  EXPECT_EQ(r.field, "StagnationEnergy");
  EXPECT_THROW(tetrahedralize(g, {"densit", false}), InputError);
}

TEST_P(Plot3dLayouts, ReadsWhatWasWritten) {
  const Layout l = GetParam();
  const std::string xyz = writeFile("p3d_" + l.name() + ".xyz", xyzFile(l));
  const std::string q = writeFile("p3d_" + l.name() + ".q", qFile(l));
  Plot3dInfo info;
  UnstructuredGrid u = readPlot3d(xyz, q, {}, &info);
  ASSERT_NO_THROW(u.validate());
  EXPECT_EQ(info.bigEndian, l.big);
  EXPECT_EQ(info.recordMarkers, l.markers);
  EXPECT_EQ(info.doublePrecision, l.dbl);
  EXPECT_EQ(info.iblank, l.iblank);
  EXPECT_EQ(info.multiGrid, l.multi);
  EXPECT_EQ(info.dimensions, 3);
  EXPECT_EQ(info.qBigEndian, l.big);
  EXPECT_EQ(info.qRecordMarkers, l.markers);
  EXPECT_EQ(info.qTrailingBytes, 0u);
  const auto grids = gridsOf(l);
  ASSERT_EQ(info.grids.size(), grids.size());
  const auto& dens = array(u.pointData, "Density").values;
  const auto& momentum = array(u.pointData, "Momentum");
  const auto& pres = array(u.pointData, "Pressure").values;
  const auto& vel = array(u.pointData, "Velocity");
  ASSERT_EQ(momentum.components, 3);
  ASSERT_EQ(vel.components, 3);
  size_t base = 0, expectCells = 0;
  for (size_t g = 0; g < grids.size(); ++g) {
    const Dims& d = grids[g];
    EXPECT_NEAR(info.grids[g].fsmach, 0.5 + double(g), 1e-7);
    EXPECT_EQ(info.grids[g].cells, size_t((d.n[0] - 1) * (d.n[1] - 1) * (d.n[2] - 1)));
    EXPECT_EQ(info.grids[g].blankedCells, l.iblank && g == 1 ? 1u : 0u);
    expectCells += info.grids[g].cells - info.grids[g].blankedCells;
    for (int k = 0; k < d.n[2]; ++k)
      for (int j = 0; j < d.n[1]; ++j)
        for (int i = 0; i < d.n[0]; ++i) {
          const size_t p = base + size_t(i + d.n[0] * (j + d.n[1] * k));
          const int gi = int(g);
          ASSERT_EQ(u.points[3 * p], coordX(gi, i, j, k));
          ASSERT_EQ(u.points[3 * p + 1], coordY(gi, i, j, k));
          ASSERT_EQ(u.points[3 * p + 2], coordZ(gi, i, j, k));
          ASSERT_EQ(dens[p], rho(gi, i, j, k));
          double v2 = 0;
          for (int c = 0; c < 3; ++c) {
            ASSERT_EQ(momentum.values[3 * p + size_t(c)], mom(c, i, j, k));
            ASSERT_DOUBLE_EQ(vel.values[3 * p + size_t(c)], mom(c, i, j, k) / rho(gi, i, j, k));
            v2 += std::pow(mom(c, i, j, k) / rho(gi, i, j, k), 2);
          }
          ASSERT_NEAR(pres[p], 0.4 * (energy(gi, i, j, k) - 0.5 * rho(gi, i, j, k) * v2), 1e-12);
          if (l.iblank) {
            ASSERT_EQ(array(u.pointData, "IBlank").values[p], blank(gi, i, j, k));
          }
        }
    base += size_t(d.points());
  }
  EXPECT_EQ(u.cellCount(), expectCells);
  // The first cell of grid 1 is blanked: its second is (1, 0, 0) of a 2x3x4 grid.
  if (l.multi) {
    const auto& ids = array(u.cellData, "GridId").values;
    ASSERT_EQ(ids.size(), u.cellCount());
    EXPECT_EQ(ids.front(), 0);
    EXPECT_EQ(ids.back(), 1);
    const size_t c = 2;                       // grid 1's first kept cell
    const int64_t b = 12;                     // grid 0's points
    std::vector<int64_t> nodes(u.connectivity.begin() + u.offsets[c], u.connectivity.begin() + u.offsets[c + 1]);
    const int64_t o = l.iblank ? 2 : 0;       // cell (0, 1, 0): origin 2 points on
    EXPECT_EQ(nodes, (std::vector<int64_t>{b + o, b + o + 1, b + o + 3, b + o + 2, b + o + 6, b + o + 7, b + o + 9, b + o + 8}));
  } else {
    EXPECT_TRUE(u.cellData.empty());
    std::vector<int64_t> nodes(u.connectivity.begin(), u.connectivity.begin() + 8);
    EXPECT_EQ(nodes, (std::vector<int64_t>{0, 1, 4, 3, 6, 7, 10, 9}));
  }
  // Keeping the blanked cells, as an option.
  Plot3dOptions keep;
  keep.keepBlankedCells = true;
  EXPECT_EQ(readPlot3d(xyz, q, keep).cellCount(), l.multi ? 8u : 2u);
}

TEST_P(Plot3dLayouts, EveryTruncationIsAnInputError) {
  const Layout l = GetParam();
  const std::string full = xyzFile(l), qfull = qFile(l);
  const std::string xyzOk = writeFile("p3d_ok_" + l.name() + ".xyz", full);
  // A C file is recognised by its size (as VTK does), so a cut one may be
  // another valid file (a cut multi-grid file read as a single grid): then
  // it must read as another layout, never as this one.
  for (size_t n = 0; n < full.size(); ++n) {
    const std::string p = writeScratch("p3d_cut_" + l.name() + ".xyz", full.substr(0, n));
    Plot3dInfo info;
    try {
      readPlot3d(p, "", {}, &info);
      EXPECT_FALSE(l.markers) << n << " bytes of " << l.name() << " read without an error";
      EXPECT_TRUE(info.multiGrid != l.multi || info.doublePrecision != l.dbl || info.iblank != l.iblank ||
                  info.dimensions != 3 || info.grids.size() != gridsOf(l).size())
          << n << " bytes of " << l.name() << " read as the same layout";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p), std::string::npos) << msg;
      EXPECT_NE(msg.find(": byte "), std::string::npos) << msg;
    }
  }
  std::string p;
  for (size_t n = 0; n < qfull.size(); ++n) {
    p = writeScratch("p3d_cut_" + l.name() + ".q", qfull.substr(0, n));
    expectBad([&] { readPlot3d(xyzOk, p); }, p, "");
  }
  std::filesystem::remove(p);
  std::filesystem::remove(writeScratch("p3d_cut_" + l.name() + ".xyz", ""));
}

INSTANTIATE_TEST_SUITE_P(AllLayouts, Plot3dLayouts, testing::ValuesIn(allLayouts()),
                         [](const testing::TestParamInfo<Layout>& i) { return i.param.name(); });

TEST(Plot3dReader, FortranSubRecords) {
  // gfortran splits records over 2 GiB; here grid 1's record is split inside a value.
  for (bool big : {true, false}) {
    Layout l{big, true, false, true, true};
    const std::string xyz = writeFile("p3d_sub.xyz", xyzFile(l, 13));
    const std::string q = writeFile("p3d_sub.q", qFile(l));
    UnstructuredGrid a = readPlot3d(xyz, q);
    UnstructuredGrid b = readPlot3d(writeFile("p3d_nosub.xyz", xyzFile(l)), q);
    EXPECT_EQ(a.points, b.points);
    EXPECT_EQ(a.connectivity, b.connectivity);
  }
}

TEST(Plot3dReader, TwoDimensionalGridGivesQuads) {
  for (bool markers : {false, true}) {
    Writer w{true, markers, false, {}};
    w.record(w.i32(3) + w.i32(2));
    std::string p;
    for (int c = 0; c < 2; ++c)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 3; ++i) p += w.real(c == 0 ? i : j);
    w.record(p);
    const std::string xyz = writeFile("p3d_2d.xyz", w.out);
    Writer wq{true, markers, false, {}};
    wq.record(wq.i32(3) + wq.i32(2));
    wq.record(wq.real(0) + wq.real(0) + wq.real(0) + wq.real(0));
    std::string s;
    for (int f = 0; f < 4; ++f)
      for (int pt = 0; pt < 6; ++pt) s += wq.real(f == 0 ? 2.0 : f == 3 ? 5.0 : 1.0);
    wq.record(s);
    const std::string q = writeFile("p3d_2d.q", wq.out);
    Plot3dInfo info;
    UnstructuredGrid u = readPlot3d(xyz, q, {}, &info);
    EXPECT_EQ(info.dimensions, 2);
    ASSERT_EQ(u.cellCount(), 2u);
    EXPECT_EQ(u.types[0], uint8_t(CellType::Quad));
    EXPECT_EQ(std::vector<int64_t>(u.connectivity.begin(), u.connectivity.begin() + 4), (std::vector<int64_t>{0, 1, 4, 3}));
    EXPECT_EQ(u.points[2], 0.0);
    const auto& m = array(u.pointData, "Momentum").values;
    EXPECT_EQ(m[0], 1.0);
    EXPECT_EQ(m[1], 1.0);
    EXPECT_EQ(m[2], 0.0);  // no z momentum in 2D
    EXPECT_DOUBLE_EQ(array(u.pointData, "Pressure").values[0], 0.4 * (5.0 - 0.5 * 2.0 * 0.5));
  }
}

TEST(Plot3dReader, ZeroDensityIsTakenAsOneAsVtkDoes) {
  Layout l{true, false, false, false, false};
  Writer w{true, false, false, {}};
  std::string q = qFile(l);
  // The first density (after 12 + 16 bytes) set to 0.
  const std::string zero = w.real(0.0);
  q.replace(28, 4, zero);
  const std::string xyz = writeFile("p3d_rho0.xyz", xyzFile(l)), qp = writeFile("p3d_rho0.q", q);
  UnstructuredGrid u = readPlot3d(xyz, qp);
  EXPECT_EQ(array(u.pointData, "Density").values[0], 0.0);
  const double m0 = mom(0, 0, 0, 0), m1 = mom(1, 0, 0, 0), m2 = mom(2, 0, 0, 0);
  EXPECT_DOUBLE_EQ(array(u.pointData, "VelocityMagnitude").values[0], std::sqrt(m0 * m0 + m1 * m1 + m2 * m2));
  EXPECT_DOUBLE_EQ(array(u.pointData, "Pressure").values[0], 0.4 * (energy(0, 0, 0, 0) - 0.5 * (m0 * m0 + m1 * m1 + m2 * m2)));
}

TEST(Plot3dReader, MalformedFilesNameTheFileAndTheByte) {
  const Layout c{true, false, false, false, false}, f{true, true, false, false, true};
  Writer wc{true, false, false, {}};
  const std::string goodXyz = writeFile("p3d_good.xyz", xyzFile(c)), goodQ = writeFile("p3d_good.q", qFile(c));
  auto bad = [&](const std::string& name, const std::string& bytes, const std::string& what) {
    const std::string p = writeFile(name, bytes);
    expectBad([&] { readPlot3d(p, ""); }, p, what);
  };
  bad("p3d_empty.xyz", "", "too short");
  bad("p3d_ascii.xyz", "3 2 2\n0 1 2 0 1 2 0 1 2\n", "ASCII");
  // Dimensions 0 and negative, in a C file and a Fortran one.
  std::string x = xyzFile(c);
  x.replace(4, 4, wc.i32(0));
  bad("p3d_dim0.xyz", x, "no PLOT3D layout");
  Writer wf{true, true, false, {}};
  std::string y = xyzFile(f);
  y.replace(12 + 4 + 4, 4, wf.i32(-3));  // grid 1's second dimension
  bad("p3d_dimneg.xyz", y, "dimension -3");
  // Absurd dimensions: refused before anything is allocated.
  std::string z = xyzFile(f);
  for (int a = 0; a < 3; ++a) z.replace(12 + 4 + 4 * size_t(a), 4, wf.i32(2000000000));
  bad("p3d_huge.xyz", z, "cannot fit");
  // A wrong record length for the coordinates.
  std::string r = xyzFile(f);
  r.replace(12 + 4 + 24 + 4, 4, wf.i32(99));
  bad("p3d_reclen.xyz", r, "");
  // A NaN coordinate: the message gives its byte.
  std::string nan = xyzFile(c);
  nan.replace(12 + 4 * 5, 4, wc.real(std::numeric_limits<double>::quiet_NaN()));
  bad("p3d_nan.xyz", nan, "byte 32: an x coordinate is nan");
  // A Q file of other dimensions, a NaN in the solution, OVERFLOW Q.
  Layout other{true, false, false, false, true};
  const std::string otherQ = writeFile("p3d_other.q", qFile(other));
  expectBad([&] { readPlot3d(goodXyz, otherQ); }, otherQ, "does not match the grid file");
  std::string qn = qFile(c);
  qn.replace(28 + 4 * 3, 4, wc.real(std::numeric_limits<double>::infinity()));
  const std::string qnan = writeFile("p3d_nan.q", qn);
  expectBad([&] { readPlot3d(goodXyz, qnan); }, qnan, "byte 40: a density is inf");
  Writer wo{true, true, false, {}};
  wo.record(wo.i32(3) + wo.i32(2) + wo.i32(2) + wo.i32(6) + wo.i32(0));
  const std::string ovf = writeFile("p3d_overflow.q", wo.out);
  const std::string fx = writeFile("p3d_f.xyz", xyzFile({true, true, false, false, false}));
  expectBad([&] { readPlot3d(fx, ovf); }, ovf, "OVERFLOW");
  EXPECT_NO_THROW(readPlot3d(goodXyz, goodQ));
}
