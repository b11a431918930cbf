// Readers on the real files of data/ (and the meshes derived from them), on small hand-written files in
// every supported encoding, and on bad files (each a clear error naming it).
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <fstream>

#include "tetvr/mesh.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

std::string writeFile(const std::string& name, const std::string& text) {
  std::string p = test::outputPath(name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// Expects readMesh(path) to throw an InputError whose message names the file and contains `what`.
void expectBad(const std::string& path, const std::string& what) {
  try {
    readMesh(path);
    ADD_FAILURE() << path << ": expected an error containing '" << what << "'";
  } catch (const InputError& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << "message: " << msg;
  }
}

const char* kLegacyAscii =
    "# vtk DataFile Version 3.0\ntwo tets and a hex\nASCII\nDATASET UNSTRUCTURED_GRID\n"
    "POINTS 9 double\n0 0 0  1 0 0  1 1 0  0 1 0  0 0 1  1 0 1  1 1 1  0 1 1  2 0 0\n"
    "CELLS 3 18\n4 0 1 3 4\n8 0 1 2 3 4 5 6 7\n3 1 8 2\n"
    "CELL_TYPES 3\n10 12 5\n"
    "POINT_DATA 9\nSCALARS temp float 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7 8\n"
    "VECTORS vel float\n1 0 0 0 1 0 0 0 1 1 1 0 3 4 0 0 0 0 1 0 0 0 1 0 0 0 1\n"
    "CELL_DATA 3\nSCALARS pressure double\nLOOKUP_TABLE default\n1.5 2.5 3.5\n";

}  // namespace

TEST(Readers, LegacyAsciiWithMixedCells) {
  auto g = readMesh(writeFile("mixed.vtk", kLegacyAscii));
  EXPECT_EQ(g.pointCount(), 9u);
  EXPECT_EQ(g.cellCount(), 3u);
  ASSERT_EQ(g.pointData.size(), 2u);
  EXPECT_EQ(g.pointData[1].components, 3);
  ASSERT_EQ(g.cellData.size(), 1u);
  TetrahedralizeReport rep;
  auto m = tetrahedralize(g, {"vel", false, false, true}, &rep);  // --split-cells
  EXPECT_TRUE(rep.fieldIsMagnitude);
  EXPECT_FLOAT_EQ(m.nodes[4].s, 5.0f);  // |(3, 4, 0)|
  EXPECT_EQ(rep.lowerDimensional, 1u);  // the triangle
  EXPECT_EQ(rep.tets, 1u + 6u);         // the tet and the hex's six
  auto c = tetrahedralize(g, {"pressure", false, true, true}, &rep);  // --cell-to-point
  EXPECT_TRUE(rep.fieldFromCells);
  EXPECT_TRUE(rep.cellToPoint);
  EXPECT_TRUE(c.cellScalars.empty());
  EXPECT_FLOAT_EQ(c.nodes[0].s, 2.0f);  // point 0 is in the tet (1.5) and the hex (2.5)
  EXPECT_FLOAT_EQ(c.nodes[8].s, 3.5f);  // only in the triangle
  // Cell data as it is: every tetrahedron carries its cell's value.
  auto k = tetrahedralize(g, {"pressure", false, false, true}, &rep);
  EXPECT_TRUE(rep.fieldFromCells);
  EXPECT_FALSE(rep.cellToPoint);
  ASSERT_EQ(k.cellScalars.size(), 7u);
  EXPECT_FLOAT_EQ(k.cellScalars[0], 1.5f);  // the tet
  for (size_t i = 1; i < 7; ++i) EXPECT_FLOAT_EQ(k.cellScalars[i], 2.5f);  // the hex's six
  EXPECT_DOUBLE_EQ(k.scalarMin, 1.5);
  EXPECT_DOUBLE_EQ(k.scalarMax, 2.5);
}

TEST(Readers, RealLegacyBinaryFiles) {
  auto g = readMesh(test::dataPath("vtk_post_small/post.vtk"));
  EXPECT_EQ(g.pointCount(), 2288u);
  EXPECT_EQ(g.cellCount(), 8750u);
  EXPECT_EQ(g.pointData.front().name, "Pressure");
  auto s = readMesh(test::dataPath("slac_pillbox/slac_pillbox_tets.vtk"));
  EXPECT_EQ(s.cellCount(), 31135u);
  EXPECT_EQ(s.pointData.size(), 3u);
  TetrahedralizeReport rep;
  auto o = loadTetMesh(test::derivedDataPath("oxygen_post_tet/post_tet.vtk"), {"velocity_magnitude", true}, &rep);
  EXPECT_EQ(rep.inputCells, 513375u);
  EXPECT_EQ(rep.mergedPoints, 1444u);  // the O-grid seam
}

TEST(Readers, OffAndVtkOfTheSameMeshAgree) {
  TetrahedralizeReport a, b;
  auto v = loadTetMesh(test::derivedDataPath("bluntfin_tet/bluntfin_tet.vtk"), {"density", false}, &a);
  auto o = loadTetMesh(test::derivedDataPath("bluntfin_tet/bluntfin_tet.off"), {}, &b);
  EXPECT_EQ(a.inputCells, 187395u);
  EXPECT_EQ(a.zeroVolume, 77u);
  EXPECT_EQ(b.zeroVolume, 77u);
  ASSERT_EQ(v.cells.size(), o.cells.size());
  ASSERT_EQ(v.nodes.size(), o.nodes.size());
  for (size_t i = 0; i < v.nodes.size(); i += 97) {
    EXPECT_NEAR(v.nodes[i].x, o.nodes[i].x, 1e-5 * (1 + std::fabs(v.nodes[i].x)));
    EXPECT_NEAR(v.nodes[i].s, o.nodes[i].s, 1e-5 * (1 + std::fabs(v.nodes[i].s)));
  }
}

TEST(Readers, RealVtuFiles) {
  TetrahedralizeReport rep;
  auto q = loadTetMesh(test::dataPath("fea_bracket_kiefer/dataset.vtu"), {}, &rep);  // Int64, zlib, UInt32 header
  EXPECT_EQ(rep.inputCells, 56786u);
  EXPECT_EQ(rep.cellTypes[24], 56786u);  // quadratic tets: corners only
  EXPECT_TRUE(rep.fieldFromCells);
  EXPECT_EQ(q.cells.size() + rep.zeroVolume, 56786u);
  auto g = readMesh(test::dataPath("vtk_post_small/post_meshio.vtu"));  // meshio, Int32, Int64 types
  EXPECT_EQ(g.pointCount(), 2288u);
  EXPECT_EQ(g.cellCount(), 8750u);
}

TEST(Readers, VtuEncodings) {
  // The same two-tet mesh as ascii, inline base64, base64 + zlib, appended raw,
  // with Float64 points, Int64 / UInt32 offsets and a UInt64 header.
  auto b64 = [](const std::string& in) {
    static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string o;
    size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
      unsigned v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
      o += a[v >> 18], o += a[(v >> 12) & 63], o += a[(v >> 6) & 63], o += a[v & 63];
    }
    if (i < in.size()) {
      unsigned v = uint8_t(in[i]) << 16;
      if (i + 1 < in.size()) v |= uint8_t(in[i + 1]) << 8;
      o += a[v >> 18], o += a[(v >> 12) & 63];
      o += i + 1 < in.size() ? a[(v >> 6) & 63] : '=';
      o += '=';
    }
    return o;
  };
  double pts[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  int64_t conn[8] = {0, 1, 2, 3, 1, 2, 3, 4};
  uint32_t offs[2] = {4, 8};
  uint8_t types[2] = {10, 10};
  float sc[5] = {0, 1, 2, 3, 4};
  auto raw = [](const void* p, size_t n) { return std::string(static_cast<const char*>(p), n); };
  auto header32 = [&](const std::string& d) { uint32_t n = uint32_t(d.size()); return raw(&n, 4) + d; };
  auto zblock = [&](const std::string& d, std::string& head) {
    uLongf cap = compressBound(uLong(d.size()));
    std::string z(cap, '\0');
    compress(reinterpret_cast<Bytef*>(z.data()), &cap, reinterpret_cast<const Bytef*>(d.data()), uLong(d.size()));
    z.resize(cap);
    uint64_t h[4] = {1, d.size(), d.size(), cap};
    head = raw(h, sizeof h);
    return z;
  };
  const std::string arrays[5] = {raw(pts, sizeof pts), raw(conn, sizeof conn), raw(offs, sizeof offs),
                                 raw(types, sizeof types), raw(sc, sizeof sc)};
  const char* types_[5] = {"Float64", "Int64", "UInt32", "UInt8", "Float32"};
  const char* names[5] = {"Points", "connectivity", "offsets", "types", "s"};
  auto doc = [&](const std::string& attrs, const std::string bodies[5], const std::string& appended) {
    std::string x = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\"" + attrs +
                    ">\n<UnstructuredGrid><Piece NumberOfPoints=\"5\" NumberOfCells=\"2\">\n";
    auto da = [&](int i, int nc) {
      return "<DataArray type=\"" + std::string(types_[i]) + "\" Name=\"" + names[i] + "\" NumberOfComponents=\"" +
             std::to_string(nc) + "\" " + bodies[i] + "</DataArray>\n";
    };
    x += "<Points>" + da(0, 3) + "</Points><Cells>" + da(1, 1) + da(2, 1) + da(3, 1) + "</Cells><PointData>" + da(4, 1) +
         "</PointData></Piece></UnstructuredGrid>" + appended + "</VTKFile>\n";
    return x;
  };
  std::string ascii[5] = {"format=\"ascii\">0 0 0 1 0 0 0 1 0 0 0 1 1 1 1", "format=\"ascii\">0 1 2 3 1 2 3 4",
                          "format=\"ascii\">4 8", "format=\"ascii\">10 10", "format=\"ascii\">0 1 2 3 4"};
  std::string bin[5], zb[5], app[5];
  std::string appended;
  for (int i = 0; i < 5; ++i) {
    bin[i] = "format=\"binary\">" + b64(header32(arrays[i]));
    std::string head;
    std::string z = zblock(arrays[i], head);
    zb[i] = "format=\"binary\">" + b64(head) + b64(z);  // two base64 chunks, as VTK writes them
    app[i] = "format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\">";
    uint64_t n = arrays[i].size();
    appended += raw(&n, 8) + arrays[i];
  }
  std::vector<std::string> files = {
      writeFile("enc_ascii.vtu", doc("", ascii, "")), writeFile("enc_b64.vtu", doc(" header_type=\"UInt32\"", bin, "")),
      writeFile("enc_zlib.vtu", doc(" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"", zb, "")),
      writeFile("enc_raw.vtu", doc(" header_type=\"UInt64\"", app, "<AppendedData encoding=\"raw\">_" + appended + "</AppendedData>"))};
  for (auto& f : files) {
    SCOPED_TRACE(f);
    auto g = readMesh(f);
    ASSERT_EQ(g.pointCount(), 5u);
    ASSERT_EQ(g.cellCount(), 2u);
    EXPECT_EQ(g.connectivity[7], 4);
    EXPECT_DOUBLE_EQ(g.points[12], 1.0);
    ASSERT_EQ(g.pointData.size(), 1u);
    EXPECT_DOUBLE_EQ(g.pointData[0].values[4], 4.0);
  }
  // A corrupt zlib block.
  std::string bad = doc(" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"", zb, "");
  size_t pos = bad.find("format=\"binary\">", bad.find("Name=\"connectivity\"")) + 16 + 44;
  bad[pos] = bad[pos] == 'A' ? 'B' : 'A';
  bad[pos + 1] = bad[pos + 1] == 'A' ? 'B' : 'A';
  expectBad(writeFile("corrupt_zlib.vtu", bad), "zlib");
  // Crafted zlib headers (block count, block size, last block, compressed
  // size) for the connectivity: every size is checked against the bytes
  // present, in arithmetic that cannot wrap (these once overflowed the
  // output buffer or read past the input), before anything is allocated.
  auto crafted = [&](uint64_t nb, uint64_t bs, uint64_t last, uint64_t cs) {
    std::string bodies[5];
    for (int i = 0; i < 5; ++i) bodies[i] = zb[i];
    std::string head;
    std::string z = zblock(arrays[1], head);
    uint64_t h[4] = {nb, bs, last, cs};
    bodies[1] = "format=\"binary\">" + b64(raw(h, sizeof h)) + b64(z);
    return doc(" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"", bodies, "");
  };
  const uint64_t n = arrays[1].size(), big = ~uint64_t(0);
  expectBad(writeFile("zlib_last.vtu", crafted(1, n, big, 20)), "larger than the block size");
  expectBad(writeFile("zlib_wrap.vtu", crafted(1, uint64_t(1) << 63, uint64_t(1) << 63, 20)), "claims");
  expectBad(writeFile("zlib_cs.vtu", crafted(1, n, n, big - 8)), "truncated");
  expectBad(writeFile("zlib_count.vtu", crafted(uint64_t(1) << 40, n, n, 20)), "beyond the data");
  expectBad(writeFile("zlib_ratio.vtu", crafted(1, uint64_t(1) << 34, uint64_t(1) << 34, 20)), "claims");
  // A negative (or fractional) appended offset is an error, not a wrapped huge one.
  std::string negative[5];
  for (int i = 0; i < 5; ++i) negative[i] = app[i];
  negative[1] = "format=\"appended\" offset=\"-8\">";
  expectBad(writeFile("negative_offset.vtu", doc(" header_type=\"UInt64\"", negative,
                                                 "<AppendedData encoding=\"raw\">_" + appended + "</AppendedData>")),
            "appended offset '-8' is not a non-negative integer");
}

TEST(Readers, WrittenVtuReadsBack) {
  auto g = readMesh(writeFile("mixed2.vtk", kLegacyAscii));
  TetMesh m = tetrahedralize(g, {}, nullptr);
  for (bool z : {true, false}) {
    std::string p = test::outputPath(z ? "rt_z.vtu" : "rt_raw.vtu");
    writeVtu(p, m, z);
    TetMesh r = loadTetMesh(p, {}, nullptr);
    ASSERT_EQ(r.cells.size(), m.cells.size());
    for (size_t i = 0; i < m.nodes.size(); ++i) EXPECT_EQ(r.nodes[i].s, m.nodes[i].s);
  }
}

TEST(Readers, BadFilesGiveClearErrors) {
  const std::string good = kLegacyAscii;
  // The good file with `len` characters at the first `at` replaced by `with`.
  auto edited = [&](const char* at, size_t len, const char* with) {
    std::string s = good;
    s.replace(s.find(at), len, with);
    return s;
  };
  expectBad(writeFile("trunc.vtk", good.substr(0, good.find("CELL_TYPES") + 14)), "end of file");
  expectBad(writeFile("wrongcount.vtk", edited("CELLS 3 18", 10, "CELLS 3 19")), "CELLS");
  expectBad(writeFile("range.vtk", edited("4 0 1 3 4", 9, "4 0 1 3 9")), "out of range");
  expectBad(writeFile("nan.vtk", edited("0 0 1  1 0 1", 5, "0 0 nan")), "non-finite");
  expectBad(writeFile("unknown.vtk", edited("10 12 5", 7, "10 99 5")), "unknown cell type 99");
  expectBad(writeFile("absurd.off", "1000000000 5\n0 0 0 1\n"), "larger than the file");
  expectBad(writeFile("wrapping.off", "2305843009213693952 0\n0 0 0\n"), "larger than the file");  // 8 x count wraps to 0
  expectBad(writeFile("short.off", "4 1\n0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n0 1 2\n"), "end of file");
  expectBad(writeFile("offrange.off", "4 1\n0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n0 1 2 7\n"), "out of range");
  expectBad(writeFile("notxml.vtu", "<VTKFile type=\"UnstructuredGrid\"><Unstr"), "XML error");
  expectBad(writeFile("empty.off", ""), "empty file");
  try {
    readMesh(test::outputPath("does-not-exist.vtk"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST(Tetrahedralize, SplitsConformAndConserveVolume) {
  // Two hexes sharing a face, a wedge on top and a pyramid beside: the shared
  // quads must be split along the same diagonal from both sides.
  UnstructuredGrid g;
  g.source = "memory";
  auto P = [&](double x, double y, double z) { g.points.insert(g.points.end(), {x, y, z}); };
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) P(x, y, z);  // ids x + 3y + 6z
  auto cell = [&](int type, std::vector<int64_t> ids) {
    g.types.push_back(uint8_t(type));
    g.connectivity.insert(g.connectivity.end(), ids.begin(), ids.end());
    g.offsets.push_back(int64_t(g.connectivity.size()));
  };
  cell(12, {0, 1, 4, 3, 6, 7, 10, 9});
  cell(12, {1, 2, 5, 4, 7, 8, 11, 10});
  P(0.5, 0.5, 2);  // 12: pyramid apex over the first hex's top
  cell(14, {6, 7, 10, 9, 12});
  P(1, 0, 2), P(2, 0, 2), P(2, 1, 2);  // 13, 14, 15: a wedge over the second hex's top
  cell(13, {7, 8, 11, 13, 14, 15});
  g.pointData.push_back({"s", 1, std::vector<double>(g.pointCount(), 1.0)});
  g.validate();
  TetrahedralizeReport rep;
  TetMesh m = tetrahedralize(g, {"", false, false, true}, &rep);  // --split-cells
  double vol = 0;
  std::map<std::array<uint32_t, 3>, int> faces;
  for (auto& c : m.cells) {
    Vec3 p[4];
    for (int k = 0; k < 4; ++k) p[k] = Vec3(m.nodes[c.v[k]].x, m.nodes[c.v[k]].y, m.nodes[c.v[k]].z);
    double v = dot(cross(p[1] - p[0], p[2] - p[0]), p[3] - p[0]) / 6;
    EXPECT_GT(v, 0) << "tets are positively oriented";
    vol += v;
    for (int f = 0; f < 4; ++f) {
      std::array<uint32_t, 3> t{};
      int q = 0;
      for (int k = 0; k < 4; ++k)
        if (k != f) t[size_t(q++)] = c.v[k];
      std::sort(t.begin(), t.end());
      ++faces[t];
    }
  }
  EXPECT_NEAR(vol, 2.0 + 1.0 / 3.0 + 0.5, 1e-6);  // two unit hexes, a pyramid of height 1, a half-unit wedge
  // Conforming: the face between the two hexes is shared by exactly two tets
  // on each of its two triangles, none is used by three.
  int shared = 0;
  for (auto& [t, n] : faces) {
    EXPECT_LE(n, 2);
    bool onPlane = true;
    for (uint32_t v : t) onPlane &= m.nodes[v].x == 1.0f && m.nodes[v].z <= 1.0f;
    if (onPlane) shared += n;
  }
  EXPECT_EQ(shared, 4);
}
