// Legacy VTK (.vtk) UNSTRUCTURED_GRID reader, ASCII and BINARY (big-endian),
// both the classic CELLS layout and the 5.1 OFFSETS/CONNECTIVITY layout.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "io/input_file.hpp"
#include "mesh/byte_reader.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {
namespace {

using mesh::ByteReader;

bool ieq(std::string_view a, std::string_view b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) { return std::toupper(x) == std::toupper(y); });
}

int typeSize(std::string_view t) {
  if (t == "bit") return 0;
  if (t == "unsigned_char" || t == "char") return 1;
  if (t == "unsigned_short" || t == "short") return 2;
  if (t == "unsigned_int" || t == "int" || t == "float") return 4;
  if (t == "unsigned_long" || t == "long" || t == "double" || t == "vtkIdType" ||
      t == "vtktypeint64" || t == "vtktypeuint64")
    return 8;
  return -1;
}

template <class T>
T loadBigEndian(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::little && sizeof(T) > 1) {
    auto* b = reinterpret_cast<unsigned char*>(&v);
    std::reverse(b, b + sizeof(T));
  }
  return v;
}

class LegacyParser {
 public:
  LegacyParser(const std::string& path) : m_in(path, io::readInputFile(path, "legacy VTK file")) {}

  UnstructuredGrid parse() {
    UnstructuredGrid g;
    g.source = m_in.path();
    auto header = m_in.line();
    if (header.find("vtk DataFile Version") == std::string_view::npos)
      m_in.fail("not a legacy VTK file (first line must be '# vtk DataFile Version x.y')");
    m_in.line();  // title
    auto mode = m_in.requireToken("ASCII or BINARY");
    if (ieq(mode, "BINARY")) m_binary = true;
    else if (!ieq(mode, "ASCII")) m_in.fail("expected ASCII or BINARY, found '" + std::string(mode) + "'");
    auto kw = m_in.requireToken("DATASET");
    if (!ieq(kw, "DATASET")) m_in.fail("expected DATASET, found '" + std::string(kw) + "'");
    auto ds = m_in.requireToken("dataset type");
    if (!ieq(ds, "UNSTRUCTURED_GRID"))
      m_in.fail("dataset type '" + std::string(ds) + "' is not supported (only UNSTRUCTURED_GRID)");

    std::vector<DataArray>* attributes = nullptr;
    size_t attributeTuples = 0;
    bool haveCells = false, haveTypes = false;
    while (!m_in.atEnd()) {
      auto key = std::string(m_in.token());
      for (auto& c : key) c = char(std::toupper(c));
      if (key == "POINTS") {
        int64_t n = count("point count");
        auto type = std::string(m_in.requireToken("point type"));
        g.points = readArray(size_t(n) * 3, type, "POINTS");
      } else if (key == "CELLS") {
        int64_t a = count("cell count"), b = count("cell list size");
        auto save = m_in.offset();
        auto next = std::string(m_in.token());
        if (ieq(next, "OFFSETS")) {
          auto ot = std::string(m_in.requireToken("offsets type"));
          auto off = readArray(size_t(a), ot, "OFFSETS");
          auto ck = m_in.requireToken("CONNECTIVITY");
          if (!ieq(ck, "CONNECTIVITY")) m_in.fail("expected CONNECTIVITY after OFFSETS");
          auto ct = std::string(m_in.requireToken("connectivity type"));
          auto conn = readArray(size_t(b), ct, "CONNECTIVITY");
          if (a < 1) m_in.fail("OFFSETS must have at least one entry");
          g.offsets.clear();
          for (double v : off) g.offsets.push_back(index(v, "OFFSETS"));
          g.connectivity.clear();
          for (double v : conn) g.connectivity.push_back(index(v, "CONNECTIVITY"));
        } else {
          m_in.seek(save);
          auto list = readArray(size_t(b), "int", "CELLS");
          g.offsets.assign(1, 0);
          g.connectivity.clear();
          size_t p = 0;
          for (int64_t c = 0; c < a; ++c) {
            if (p >= list.size()) m_in.fail("CELLS list is shorter than its " + std::to_string(a) + " cells");
            int64_t k = index(list[p++], "CELLS point count");
            if (k < 0 || p + size_t(k) > list.size())
              m_in.fail("CELLS entry " + std::to_string(c) + " has a bad point count " + std::to_string(k));
            for (int64_t j = 0; j < k; ++j) g.connectivity.push_back(index(list[p++], "CELLS point index"));
            g.offsets.push_back(int64_t(g.connectivity.size()));
          }
          if (p != list.size()) m_in.fail("CELLS list size " + std::to_string(b) + " does not match its cells");
        }
        haveCells = true;
      } else if (key == "CELL_TYPES") {
        int64_t n = count("cell type count");
        auto t = readArray(size_t(n), "int", "CELL_TYPES");
        g.types.resize(t.size());
        for (size_t i = 0; i < t.size(); ++i) {
          if (t[i] < 0 || t[i] > 255) m_in.fail("cell type " + std::to_string(t[i]) + " out of range");
          g.types[i] = uint8_t(t[i]);
        }
        haveTypes = true;
      } else if (key == "POINT_DATA" || key == "CELL_DATA") {
        attributeTuples = size_t(count("attribute tuple count"));
        attributes = key == "POINT_DATA" ? &g.pointData : &g.cellData;
      } else if (key == "SCALARS") {
        auto name = std::string(m_in.requireToken("scalar name"));
        auto type = std::string(m_in.requireToken("scalar type"));
        auto rest = m_in.line();
        int nc = 1;
        if (!trim(rest).empty()) nc = std::max(1, std::atoi(std::string(trim(rest)).c_str()));
        auto save = m_in.offset();
        auto lt = m_in.token();
        if (ieq(lt, "LOOKUP_TABLE")) m_in.line();
        else m_in.seek(save);
        addAttribute(attributes, name, nc, attributeTuples, type);
      } else if (key == "VECTORS" || key == "NORMALS") {
        auto name = std::string(m_in.requireToken("vector name"));
        auto type = std::string(m_in.requireToken("vector type"));
        addAttribute(attributes, name, 3, attributeTuples, type);
      } else if (key == "TENSORS") {
        auto name = std::string(m_in.requireToken("tensor name"));
        auto type = std::string(m_in.requireToken("tensor type"));
        addAttribute(attributes, name, 9, attributeTuples, type);
      } else if (key == "TEXTURE_COORDINATES") {
        auto name = std::string(m_in.requireToken("name"));
        int nc = int(count("dimension"));
        auto type = std::string(m_in.requireToken("type"));
        addAttribute(attributes, name, nc, attributeTuples, type);
      } else if (key == "COLOR_SCALARS") {
        auto name = std::string(m_in.requireToken("name"));
        int nc = int(count("components"));
        if (m_binary) addAttribute(attributes, name, nc, attributeTuples, "unsigned_char");
        else addAttribute(attributes, name, nc, attributeTuples, "float");
      } else if (key == "LOOKUP_TABLE") {
        m_in.requireToken("table name");
        int64_t n = count("table size");
        readArray(size_t(n) * 4, m_binary ? "unsigned_char" : "float", "LOOKUP_TABLE");
      } else if (key == "FIELD") {
        m_in.requireToken("field name");
        int64_t n = count("array count");
        for (int64_t i = 0; i < n; ++i) {
          auto name = std::string(m_in.requireToken("array name"));
          if (ieq(name, "METADATA")) { skipMetadata(); --i; continue; }
          int nc = int(count("components"));
          int64_t nt = count("tuples");
          auto type = std::string(m_in.requireToken("type"));
          auto values = readArray(size_t(nc) * size_t(nt), type, name.c_str());
          // Field arrays before POINT_DATA/CELL_DATA are dataset-level: ignore them.
          if (attributes) {
            if (size_t(nt) != attributeTuples)
              m_in.fail("field array '" + name + "' has " + std::to_string(nt) + " tuples, expected " +
                        std::to_string(attributeTuples));
            attributes->push_back({name, nc, std::move(values)});
          }
        }
      } else if (key == "METADATA") {
        skipMetadata();
      } else {
        m_in.fail("unknown keyword '" + key.substr(0, 40) + "'");
      }
    }
    if (g.points.empty() && !haveCells) m_in.fail("no POINTS and no CELLS: empty mesh");
    if (!haveCells) m_in.fail("no CELLS section");
    if (!haveTypes) m_in.fail("no CELL_TYPES section");
    return g;
  }

 private:
  static std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace((unsigned char)s.front())) s.remove_prefix(1);
    while (!s.empty() && std::isspace((unsigned char)s.back())) s.remove_suffix(1);
    return s;
  }
  // An index or count read as a number: integral and within range (a
  // fractional or huge value is an error, not a silent truncation).
  int64_t index(double v, const char* what) {
    if (!(v == std::floor(v)) || std::fabs(v) > 9007199254740992.0)
      m_in.fail(std::string(what) + " " + std::to_string(v) + " is not an integer index");
    return int64_t(v);
  }
  int64_t count(const char* what) {
    int64_t n = m_in.integer(what);
    if (n < 0) m_in.fail(std::string("negative ") + what);
    // Absurd sizes: every value takes at least one byte in either mode.
    if (uint64_t(n) > m_in.remaining() + 1)
      m_in.fail(std::string(what) + " " + std::to_string(n) + " is larger than the rest of the file (truncated file or wrong count)");
    return n;
  }
  void skipMetadata() {
    // METADATA blocks end with an empty line.
    m_in.line();
    while (m_in.remaining() > 0) {
      auto l = trim(m_in.line());
      if (l.empty()) break;
    }
  }
  void addAttribute(std::vector<DataArray>* attrs, const std::string& name, int nc, size_t tuples,
                    const std::string& type) {
    if (!attrs) m_in.fail("attribute '" + name + "' before POINT_DATA or CELL_DATA");
    auto values = readArray(tuples * size_t(nc), type, name.c_str());
    attrs->push_back({name, nc, std::move(values)});
  }

  std::vector<double> readArray(size_t n, const std::string& type, const char* what) {
    int ts = typeSize(type);
    if (ts < 0) m_in.fail("unknown data type '" + type + "' for " + what);
    // The count (a product of header numbers: tuples x components) against
    // the bytes that could hold it, before anything is allocated: a value
    // takes at least one byte in ASCII, its size in binary.
    const uint64_t room = m_in.remaining() + 1;
    if ((!m_binary || ts == 0) ? n > room : n > room / uint64_t(ts))
      m_in.fail(std::string(what) + ": " + std::to_string(n) + " values cannot fit in the rest of the file (" +
                std::to_string(m_in.remaining()) + " bytes)");
    std::vector<double> out(n);
    if (!m_binary) {
      for (size_t i = 0; i < n; ++i) out[i] = m_in.real(what);
      return out;
    }
    if (ts == 0) m_in.fail(std::string("bit arrays are not supported (") + what + ")");
    // Binary data begins after the newline that ends the header line.
    if (!m_in.atLineStart()) m_in.line();
    const char* p = m_in.take(n * size_t(ts), what);
    for (size_t i = 0; i < n; ++i, p += ts) {
      if (type == "float") out[i] = loadBigEndian<float>(p);
      else if (type == "double") out[i] = loadBigEndian<double>(p);
      else if (type == "int") out[i] = loadBigEndian<int32_t>(p);
      else if (type == "unsigned_int") out[i] = loadBigEndian<uint32_t>(p);
      else if (type == "short") out[i] = loadBigEndian<int16_t>(p);
      else if (type == "unsigned_short") out[i] = loadBigEndian<uint16_t>(p);
      else if (type == "char") out[i] = double(int8_t(*p));
      else if (type == "unsigned_char") out[i] = double(uint8_t(*p));
      else if (type == "unsigned_long" || type == "vtktypeuint64") out[i] = double(loadBigEndian<uint64_t>(p));
      else out[i] = double(loadBigEndian<int64_t>(p));
    }
    return out;
  }

  ByteReader m_in;
  bool m_binary = false;
};

}  // namespace

UnstructuredGrid readVtkLegacy(const std::string& path) {
  UnstructuredGrid g = LegacyParser(path).parse();
  g.validate();
  return g;
}

}  // namespace tetvr
