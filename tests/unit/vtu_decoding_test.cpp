// The bulk decoders behind the .vtu and legacy .vtk readers: base64 chunks
// (against RFC 4648's vectors), and files written here in every layout the
// readers take - raw, base64 or inline, uncompressed or in zlib blocks whose
// size does or does not hold whole values, either byte order, one or two
// pieces, one or two threads - each read back and compared with the values
// that were written.
#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>

#include "mesh/base64.hpp"
#include "mesh/vtu_share.hpp"
#include "tetvr/mesh.hpp"
#include "test_util.hpp"

using namespace tetvr;

namespace {

std::string decode64(std::string_view text, size_t maxChars = size_t(1) << 20, bool* ok = nullptr) {
  auto plan = mesh::planBase64(text, maxChars);
  if (ok) *ok = plan.badAt == SIZE_MAX;
  std::vector<uint8_t> out(plan.bytes);
  for (auto& s : plan.segments)
    if (!mesh::decodeBase64Segment(text, s, out.data()) && ok) *ok = false;
  return std::string(out.begin(), out.end());
}

std::string encode64(const std::string& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                reinterpret_cast<const unsigned char*>(bytes.data()), int(bytes.size()));
  out.resize(size_t(n));
  return out;
}

// Values stored in a file of either byte order.
template <class T>
std::string stored(const std::vector<T>& v, bool big) {
  std::string s(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  if (big && sizeof(T) > 1)
    for (size_t i = 0; i < s.size(); i += sizeof(T)) std::reverse(s.begin() + long(i), s.begin() + long(i + sizeof(T)));
  return s;
}

enum class Layout { AppendedRaw, AppendedBase64, Inline };

struct Array {
  std::string section, type, name;
  int components;
  std::string bytes;  // in the file's byte order
};

struct VtuSpec {
  Layout layout = Layout::AppendedRaw;
  size_t blockSize = 0;  // 0: uncompressed
  bool big = false, header64 = true;
};

// One array's bytes as VTK writes them: a header (the byte count, or the
// block table) and the data, or the zlib blocks.
std::pair<std::string, std::string> encodeArray(const std::string& data, const VtuSpec& spec) {
  auto header = [&](std::vector<uint64_t> h) {
    if (spec.header64) return stored(h, spec.big);
    std::vector<uint32_t> h32(h.begin(), h.end());
    return stored(h32, spec.big);
  };
  if (!spec.blockSize) return {header({data.size()}), data};
  std::vector<uint64_t> head{0, spec.blockSize, 0};
  std::string blocks;
  for (size_t at = 0; at < data.size(); at += spec.blockSize) {
    const size_t n = std::min(spec.blockSize, data.size() - at);
    uLongf cap = compressBound(uLong(n));
    std::string z(cap, '\0');
    compress(reinterpret_cast<Bytef*>(z.data()), &cap, reinterpret_cast<const Bytef*>(data.data() + at), uLong(n));
    z.resize(cap);
    blocks += z;
    head.push_back(cap);
    ++head[0];
    head[2] = n == spec.blockSize ? 0 : n;
  }
  return {header(head), blocks};
}

std::string writeVtuFile(const std::string& name, const std::vector<std::vector<Array>>& pieces,
                         const std::vector<std::pair<size_t, size_t>>& counts, const VtuSpec& spec) {
  std::string xml = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"" +
                    std::string(spec.big ? "BigEndian" : "LittleEndian") + "\" header_type=\"" +
                    (spec.header64 ? "UInt64" : "UInt32") + "\"" +
                    (spec.blockSize ? " compressor=\"vtkZLibDataCompressor\"" : "") + ">\n<UnstructuredGrid>\n";
  std::string appended;
  for (size_t p = 0; p < pieces.size(); ++p) {
    xml += "<Piece NumberOfPoints=\"" + std::to_string(counts[p].first) + "\" NumberOfCells=\"" +
           std::to_string(counts[p].second) + "\">\n";
    for (const char* sec : {"Points", "Cells", "PointData", "CellData"}) {
      xml += std::string("<") + sec + ">\n";
      for (auto& a : pieces[p]) {
        if (a.section != sec) continue;
        auto [head, body] = encodeArray(a.bytes, spec);
        xml += "<DataArray type=\"" + a.type + "\" Name=\"" + a.name + "\" NumberOfComponents=\"" +
               std::to_string(a.components) + "\" ";
        // VTK: a compressed array's header and blocks are two base64 chunks,
        // an uncompressed one's header and data one.
        const std::string text = spec.blockSize ? encode64(head) + encode64(body) : encode64(head + body);
        if (spec.layout == Layout::Inline) {
          xml += "format=\"binary\">\n    " + text + "\n  </DataArray>\n";
        } else {
          xml += "format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
          appended += spec.layout == Layout::AppendedRaw ? head + body : text;
        }
      }
      xml += std::string("</") + sec + ">\n";
    }
    xml += "</Piece>\n";
  }
  xml += "</UnstructuredGrid>\n";
  if (spec.layout != Layout::Inline)
    xml += "<AppendedData encoding=\"" + std::string(spec.layout == Layout::AppendedRaw ? "raw" : "base64") + "\">\n  _" +
           appended + "\n</AppendedData>\n";
  xml += "</VTKFile>\n";
  const std::string path = test::outputPath(name);
  std::ofstream(path, std::ios::binary) << xml;
  return path;
}

// A random mesh of tets, as the values a reader must give back.
struct Mesh {
  std::vector<float> points;
  std::vector<int64_t> connectivity;
  std::vector<int32_t> offsets;
  std::vector<uint8_t> types;
  std::vector<double> pointScalar;
  std::vector<uint16_t> cellPair;  // two components
};

Mesh randomMesh(size_t np, size_t nc, unsigned seed) {
  std::mt19937 rng(seed);
  Mesh m;
  for (size_t i = 0; i < 3 * np; ++i) m.points.push_back(float(rng() % 100000) * 0.01f);
  for (size_t c = 0; c < nc; ++c) {
    for (int k = 0; k < 4; ++k) m.connectivity.push_back(int64_t(rng() % np));
    m.offsets.push_back(int32_t(4 * (c + 1)));
    m.types.push_back(10);
  }
  for (size_t i = 0; i < np; ++i) m.pointScalar.push_back(double(rng()) / 7.0);
  for (size_t i = 0; i < 2 * nc; ++i) m.cellPair.push_back(uint16_t(rng()));
  return m;
}

std::vector<Array> arraysOf(const Mesh& m, bool big) {
  return {{"Points", "Float32", "Points", 3, stored(m.points, big)},
          {"Cells", "Int64", "connectivity", 1, stored(m.connectivity, big)},
          {"Cells", "Int32", "offsets", 1, stored(m.offsets, big)},
          {"Cells", "UInt8", "types", 1, stored(m.types, big)},
          {"PointData", "Float64", "s", 1, stored(m.pointScalar, big)},
          {"CellData", "UInt16", "pair", 2, stored(m.cellPair, big)}};
}

void expectMesh(const UnstructuredGrid& g, const Mesh& m) {
  ASSERT_EQ(g.pointCount(), m.points.size() / 3);
  ASSERT_EQ(g.cellCount(), m.types.size());
  for (size_t i = 0; i < m.points.size(); ++i) ASSERT_EQ(g.points[i], double(m.points[i])) << "point value " << i;
  ASSERT_EQ(g.connectivity, m.connectivity);
  ASSERT_EQ(g.offsets.size(), m.offsets.size() + 1);
  for (size_t i = 0; i < m.offsets.size(); ++i) ASSERT_EQ(g.offsets[i + 1], m.offsets[i]);
  ASSERT_EQ(g.types, m.types);
  ASSERT_EQ(g.pointData.size(), 1u);
  ASSERT_EQ(g.pointData[0].values, m.pointScalar);
  ASSERT_EQ(g.cellData.size(), 1u);
  ASSERT_EQ(g.cellData[0].components, 2);
  ASSERT_EQ(g.cellData[0].values.size(), m.cellPair.size());
  for (size_t i = 0; i < m.cellPair.size(); ++i) ASSERT_EQ(g.cellData[0].values[i], double(m.cellPair[i]));
}

struct ThreadsEnv {
  explicit ThreadsEnv(int n) { setenv("TETVR_THREADS", std::to_string(n).c_str(), 1); }
  ~ThreadsEnv() { unsetenv("TETVR_THREADS"); }
};

}  // namespace

TEST(Base64, Rfc4648Vectors) {
  EXPECT_EQ(decode64(""), "");
  EXPECT_EQ(decode64("Zg=="), "f");
  EXPECT_EQ(decode64("Zm8="), "fo");
  EXPECT_EQ(decode64("Zm9v"), "foo");
  EXPECT_EQ(decode64("Zm9vYg=="), "foob");
  EXPECT_EQ(decode64("Zm9vYmE="), "fooba");
  EXPECT_EQ(decode64("Zm9vYmFy"), "foobar");
}

TEST(Base64, ChunksSegmentsAndTails) {
  EXPECT_EQ(decode64("Zg==Zm8=Zm9vYmFy"), "ffofoobar");  // padded chunks back to back, as VTK writes them
  EXPECT_EQ(decode64("Zm8"), "fo");                      // an unpadded tail
  EXPECT_EQ(decode64("Zm9vYg"), "foob");
  std::string long64;
  for (int i = 0; i < 50; ++i) long64 += "Zm9vYmFy";
  const std::string whole = decode64(long64 + "Zg==");
  EXPECT_EQ(whole.size(), 301u);
  for (size_t seg : {4u, 8u, 12u, 100u}) EXPECT_EQ(decode64(long64 + "Zg==", seg), whole) << "segments of " << seg;
}

TEST(Base64, BadTextIsRefused) {
  for (const char* bad : {"Z===", "Zm9vY", "=Zm9", "Zm=v", "Zm9v!!!!", "Zm9vYmFy----", "Zm9v\nYmFy"}) {
    bool ok = true;
    decode64(bad, size_t(1) << 20, &ok);
    EXPECT_FALSE(ok) << "'" << bad << "'";
  }
}

TEST(VtuDecoding, EveryLayoutBlockSizeByteOrderAndThreadCount) {
  const Mesh m = randomMesh(300, 500, 1);
  int files = 0;
  for (Layout layout : {Layout::AppendedRaw, Layout::AppendedBase64, Layout::Inline})
    for (size_t blockSize : {size_t(0), size_t(64), size_t(30), size_t(1) << 20})
      for (bool big : {false, true})
        for (int threads : {1, 2}) {
          VtuSpec spec{layout, blockSize, big, blockSize != 30};
          const std::string name = "dec_" + std::to_string(int(layout)) + "_" + std::to_string(blockSize) + "_" +
                                   (big ? "be" : "le") + ".vtu";
          SCOPED_TRACE(name + ", " + std::to_string(threads) + " thread(s)");
          const std::string path = writeVtuFile(name, {arraysOf(m, big)}, {{300, 500}}, spec);
          ThreadsEnv env(threads);
          expectMesh(readVtu(path), m);
          ++files;
        }
  EXPECT_EQ(files, 48);
}

TEST(VtuDecoding, TwoPiecesLeadingZeroOffsetsAndSurplusValues) {
  // Piece 1 writes its offsets with the leading 0 (nc + 1 entries) and
  // four connectivity values more than its offsets use.
  const Mesh a = randomMesh(40, 30, 2), b = randomMesh(50, 20, 3);
  for (size_t blockSize : {size_t(0), size_t(48)}) {
    VtuSpec spec{Layout::AppendedRaw, blockSize, false, true};
    std::vector<Array> second = arraysOf(b, false);
    std::vector<int32_t> offs{0};
    offs.insert(offs.end(), b.offsets.begin(), b.offsets.end());
    std::vector<int64_t> conn = b.connectivity;
    conn.insert(conn.end(), {7, 7, 7, 7});
    second[1].bytes = stored(conn, false);
    second[2].bytes = stored(offs, false);
    const std::string path = writeVtuFile("two_pieces_" + std::to_string(blockSize) + ".vtu",
                                          {arraysOf(a, false), second}, {{40, 30}, {50, 20}}, spec);
    SCOPED_TRACE(path);
    for (int threads : {1, 2}) {
      ThreadsEnv env(threads);
      const UnstructuredGrid g = readVtu(path);
      ASSERT_EQ(g.pointCount(), 90u);
      ASSERT_EQ(g.cellCount(), 50u);
      ASSERT_EQ(g.connectivity.size(), 200u);
      for (size_t i = 0; i < 120; ++i) EXPECT_EQ(g.connectivity[i], a.connectivity[i]);
      for (size_t i = 0; i < 80; ++i) EXPECT_EQ(g.connectivity[120 + i], b.connectivity[i] + 40) << i;
      for (size_t c = 0; c <= 50; ++c) EXPECT_EQ(g.offsets[c], int64_t(4 * c));
      EXPECT_EQ(g.points[3 * 40], double(b.points[0]));
      EXPECT_EQ(g.pointData[0].values[40], b.pointScalar[0]);
      EXPECT_EQ(g.cellData[0].values[60], double(b.cellPair[0]));
      int pieces = 0;
      expectMesh(readVtuPieces(path, 0, 1, &pieces), a);
      EXPECT_EQ(pieces, 2);
      const UnstructuredGrid only = readVtuPieces(path, 1, 1);
      ASSERT_EQ(only.cellCount(), 20u);
      for (size_t i = 0; i < 80; ++i) EXPECT_EQ(only.connectivity[i], b.connectivity[i]);
    }
  }
}

TEST(VtuDecoding, TheFirstBadArrayIsReportedWhateverTheThreads) {
  const Mesh m = randomMesh(300, 500, 4);
  VtuSpec spec{Layout::AppendedRaw, 64, false, true};
  const std::vector<Array> arrays = arraysOf(m, false);
  const std::string path = writeVtuFile("bad_two.vtu", {arrays}, {{300, 500}}, spec);
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  // Two arrays corrupted after the fact: the points' block 2 and the
  // connectivity's block 4. The points come first in the file.
  auto corrupt = [&](const Array& a, int block) {
    auto [head, body] = encodeArray(a.bytes, spec);
    size_t at = text.find(body.substr(0, 40));
    ASSERT_NE(at, std::string::npos);
    std::vector<uint64_t> table(head.size() / 8);
    std::memcpy(table.data(), head.data(), head.size());
    for (int b = 0; b < block; ++b) at += size_t(table[3 + size_t(b)]);
    for (size_t k = 2; k < 6; ++k) text[at + k] = char(~text[at + k]);
  };
  corrupt(arrays[1], 4);
  corrupt(arrays[0], 2);
  std::ofstream(path, std::ios::binary) << text;
  for (int threads : {1, 2, 2, 2}) {
    ThreadsEnv env(threads);
    try {
      readVtu(path);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find("Points: corrupt zlib block 2"), std::string::npos) << msg;
      EXPECT_NE(msg.find("appended data at byte"), std::string::npos) << msg;
    }
  }
}

TEST(LegacyDecoding, BinaryArraysOfEveryLayout) {
  // A big-endian legacy file: float points, classic CELLS; then the same
  // mesh with 5.1 OFFSETS/CONNECTIVITY (vtktypeint64), double and short
  // attributes and a FIELD of unsigned_char.
  const Mesh m = randomMesh(30, 20, 5);
  for (bool classic : {true, false}) {
    std::string f = "# vtk DataFile Version 5.1\nbinary\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 30 float\n";
    f += stored(m.points, true) + "\n";
    if (classic) {
      std::vector<int32_t> list;
      for (size_t c = 0; c < 20; ++c) {
        list.push_back(4);
        for (int k = 0; k < 4; ++k) list.push_back(int32_t(m.connectivity[4 * c + size_t(k)]));
      }
      f += "CELLS 20 100\n" + stored(list, true) + "\n";
    } else {
      std::vector<int64_t> offs{0};
      for (auto o : m.offsets) offs.push_back(o);
      f += "CELLS 21 80\nOFFSETS vtktypeint64\n" + stored(offs, true) + "\nCONNECTIVITY vtktypeint64\n" +
           stored(m.connectivity, true) + "\n";
    }
    std::vector<int32_t> types(m.types.begin(), m.types.end());
    f += "CELL_TYPES 20\n" + stored(types, true) + "\n";
    f += "POINT_DATA 30\nSCALARS s double 1\nLOOKUP_TABLE default\n" + stored(m.pointScalar, true) + "\n";
    std::vector<int16_t> shorts;
    for (size_t c = 0; c < 20; ++c) shorts.push_back(int16_t(int(c) - 10));
    std::vector<uint8_t> bytes;
    for (size_t c = 0; c < 40; ++c) bytes.push_back(uint8_t(200 + c));
    f += "CELL_DATA 20\nSCALARS sh short 1\nLOOKUP_TABLE default\n" + stored(shorts, true) + "\nFIELD f 1\nuc 2 20 unsigned_char\n" +
         std::string(bytes.begin(), bytes.end()) + "\n";
    const std::string path = test::outputPath(classic ? "legacy_classic.vtk" : "legacy_51.vtk");
    std::ofstream(path, std::ios::binary) << f;
    SCOPED_TRACE(path);
    const UnstructuredGrid g = readVtkLegacy(path);
    ASSERT_EQ(g.pointCount(), 30u);
    for (size_t i = 0; i < m.points.size(); ++i) ASSERT_EQ(g.points[i], double(m.points[i]));
    ASSERT_EQ(g.connectivity, m.connectivity);
    for (size_t c = 0; c < 20; ++c) ASSERT_EQ(g.offsets[c + 1], m.offsets[c]);
    ASSERT_EQ(g.types, m.types);
    ASSERT_EQ(g.pointData.size(), 1u);
    EXPECT_EQ(g.pointData[0].values, m.pointScalar);
    ASSERT_EQ(g.cellData.size(), 2u);
    for (size_t c = 0; c < 20; ++c) EXPECT_EQ(g.cellData[0].values[c], double(int(c) - 10));
    EXPECT_EQ(g.cellData[1].components, 2);
    for (size_t c = 0; c < 40; ++c) EXPECT_EQ(g.cellData[1].values[c], double(200 + c));
  }
}

// Cooperative reading (mesh/vtu_share.hpp): every share of every layout
// holds exactly its cells of the written mesh and the points they use, in
// file order, with their values; one zlib block bigger than the streaming
// threshold (16 MiB, a writer's one block per array) is read in shares too.
namespace {
void expectShares(const std::string& path, const Mesh& m, int parts) {
  const size_t nc = m.types.size();
  for (int r = 0; r < parts; ++r) {
    SCOPED_TRACE("share " + std::to_string(r) + " of " + std::to_string(parts));
    const mesh::VtuShare s = mesh::readVtuShare(path, r, parts);
    const size_t c0 = nc * size_t(r) / size_t(parts), c1 = nc * size_t(r + 1) / size_t(parts);
    ASSERT_EQ(s.firstCell, c0);
    ASSERT_EQ(s.cells, nc);
    ASSERT_EQ(s.points, m.points.size() / 3);
    const UnstructuredGrid& g = s.grid;
    ASSERT_EQ(g.cellCount(), c1 - c0);
    ASSERT_TRUE(std::is_sorted(s.ids.begin(), s.ids.end()));
    ASSERT_EQ(g.pointCount(), s.ids.size());
    std::vector<bool> used(m.points.size() / 3, false);
    for (size_t c = c0; c < c1; ++c) {
      ASSERT_EQ(g.types[c - c0], m.types[c]);
      ASSERT_EQ(g.offsets[c - c0 + 1] - g.offsets[c - c0], 4);
      for (int k = 0; k < 4; ++k) {
        const int64_t local = g.connectivity[size_t(g.offsets[c - c0]) + size_t(k)];
        ASSERT_EQ(int64_t(s.ids[size_t(local)]), m.connectivity[4 * c + size_t(k)]) << "cell " << c;
        used[size_t(m.connectivity[4 * c + size_t(k)])] = true;
      }
      for (int k = 0; k < 2; ++k) ASSERT_EQ(g.cellData[0].values[2 * (c - c0) + size_t(k)], double(m.cellPair[2 * c + size_t(k)]));
    }
    ASSERT_EQ(size_t(std::count(used.begin(), used.end(), true)), s.ids.size());  // those points, no more
    for (size_t i = 0; i < s.ids.size(); ++i) {
      for (int k = 0; k < 3; ++k) ASSERT_EQ(g.points[3 * i + size_t(k)], double(m.points[3 * s.ids[i] + size_t(k)]));
      ASSERT_EQ(g.pointData[0].values[i], m.pointScalar[s.ids[i]]);
    }
  }
}
}  // namespace

TEST(VtuShares, EveryShareOfEveryLayout) {
  const Mesh m = randomMesh(300, 500, 5);
  for (Layout layout : {Layout::AppendedRaw, Layout::AppendedBase64, Layout::Inline})
    for (size_t blockSize : {size_t(0), size_t(64), size_t(30), size_t(1) << 20})
      for (bool big : {false, true}) {
        VtuSpec spec{layout, blockSize, big, blockSize != 30};
        const std::string name = "share_" + std::to_string(int(layout)) + "_" + std::to_string(blockSize) + (big ? "be" : "le") + ".vtu";
        SCOPED_TRACE(name);
        const std::string path = writeVtuFile(name, {arraysOf(m, big)}, {{300, 500}}, spec);
        const mesh::VtuLayout l = mesh::probeVtu(path);
        EXPECT_EQ(l.pieces, 1);
        EXPECT_TRUE(l.shareable) << l.why;  // (ascii arrays are not)
        // (More shares than cells: some are empty.)
        for (int parts : {1, 2, 3, 7, layout == Layout::AppendedRaw && blockSize == 64 ? 600 : 4}) {
          ThreadsEnv env(parts % 2 + 1);
          expectShares(path, m, parts);
        }
      }
}

TEST(VtuShares, OneBigBlockIsStreamed) {
  // 1.45M points: 17.4 MB of Float32 coordinates in one zlib block.
  const Mesh m = randomMesh(1450000, 2000, 6);
  VtuSpec spec{Layout::AppendedRaw, size_t(1) << 26, false, true};
  const std::string path = writeVtuFile("share_big_block.vtu", {arraysOf(m, false)}, {{1450000, 2000}}, spec);
  expectShares(path, m, 3);
}

TEST(VtuShares, ErrorsNameTheFileAndTheFilesCell) {
  Mesh m = randomMesh(50, 40, 7);
  m.connectivity[4 * 33 + 2] = 50;  // out of range, in cell 33
  const std::string path = writeVtuFile("share_bad_index.vtu", {arraysOf(m, false)}, {{50, 40}}, {Layout::AppendedRaw, 64});
  EXPECT_NO_THROW(mesh::readVtuShare(path, 0, 2));  // cells 0-19
  try {
    mesh::readVtuShare(path, 1, 2);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cell 33 uses point index 50, out of range [0, 50)"), std::string::npos) << e.what();
  }
}

TEST(VtuShares, CutOrFlippedFilesGiveAnInputError) {
  // Every share of a file cut short, or with a byte flipped, anywhere:
  // either the share (a flip in a value) or an InputError naming the file,
  // never a crash or another exception.
  const Mesh m = randomMesh(120, 200, 8);
  for (const VtuSpec spec : {VtuSpec{Layout::AppendedRaw, 0}, VtuSpec{Layout::AppendedRaw, 256},
                             VtuSpec{Layout::AppendedBase64, 256}, VtuSpec{Layout::Inline, 0}}) {
    const std::string path = writeVtuFile("share_cut_" + std::to_string(int(spec.layout)) + "_" + std::to_string(spec.blockSize) + ".vtu",
                                          {arraysOf(m, false)}, {{120, 200}}, spec);
    std::string text;
    {
      std::ifstream in(path, std::ios::binary);
      text.assign(std::istreambuf_iterator<char>(in), {});
    }
    const size_t start = spec.layout == Layout::Inline ? text.find("<Points") : text.find("<AppendedData");
    std::mt19937 rng(9);
    int errors = 0, reads = 0;
    for (int trial = 0; trial < 80; ++trial) {
      std::string bad = text;
      if (trial % 2) bad.resize(start + size_t(rng()) % (text.size() - start));
      else bad[start + size_t(rng()) % (text.size() - start)] ^= char(1 << (rng() % 8));
      const std::string cut = test::outputPath("share_cut.vtu");
      std::ofstream(cut, std::ios::binary) << bad;
      for (int part = 0; part < 3; ++part) {
        try {
          mesh::readVtuShare(cut, part, 3);
          ++reads;
        } catch (const InputError& e) {
          ++errors;
          EXPECT_NE(std::string(e.what()).find(cut), std::string::npos) << e.what();
        }
      }
    }
    EXPECT_GT(errors, 40) << reads << " reads";
  }
}
