// Legacy VTK (.vtk) UNSTRUCTURED_GRID reader, ASCII and BINARY (big-endian),
// both the classic CELLS layout and the 5.1 OFFSETS/CONNECTIVITY layout.
// The file is mapped, not copied; each array is converted in one pass
// (big-endian binary: one byte swap per value, the type picked once per
// array) straight into the grid's arrays.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <type_traits>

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

enum class Stored { Bit, Char, UChar, Short, UShort, Int, UInt, Long, ULong, Float, Double, Unknown };

Stored storedType(std::string_view t) {
  if (t == "bit") return Stored::Bit;
  if (t == "char") return Stored::Char;
  if (t == "unsigned_char") return Stored::UChar;
  if (t == "short") return Stored::Short;
  if (t == "unsigned_short") return Stored::UShort;
  if (t == "int") return Stored::Int;
  if (t == "unsigned_int") return Stored::UInt;
  if (t == "long" || t == "vtkIdType" || t == "vtktypeint64") return Stored::Long;
  if (t == "unsigned_long" || t == "vtktypeuint64") return Stored::ULong;
  if (t == "float") return Stored::Float;
  if (t == "double") return Stored::Double;
  return Stored::Unknown;
}

template <class T>
T loadBigEndian(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::little && sizeof(T) > 1) {
    using U = std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>;
    U u;
    std::memcpy(&u, &v, sizeof u);
    if constexpr (sizeof(T) == 2) u = __builtin_bswap16(u);
    else if constexpr (sizeof(T) == 4) u = __builtin_bswap32(u);
    else u = __builtin_bswap64(u);
    std::memcpy(&v, &u, sizeof v);
  }
  return v;
}

// Calls put(i, value) for n big-endian values of type T at p: one pass, the
// type chosen once per array, not per value.
template <class T, class F>
void eachBigEndian(const char* p, size_t n, F& put) {
  for (size_t i = 0; i < n; ++i) put(i, loadBigEndian<T>(p + i * sizeof(T)));
}

class LegacyParser {
 public:
  explicit LegacyParser(const std::string& path) : m_in(mesh::MappedFile(path)) {}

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
        g.points = readReals(size_t(n) * 3, type, "POINTS");
      } else if (key == "CELLS") {
        int64_t a = count("cell count"), b = count("cell list size");
        auto save = m_in.offset();
        auto next = std::string(m_in.token());
        if (ieq(next, "OFFSETS")) {
          auto ot = std::string(m_in.requireToken("offsets type"));
          g.offsets = readIndices(size_t(a), ot, "OFFSETS");
          auto ck = m_in.requireToken("CONNECTIVITY");
          if (!ieq(ck, "CONNECTIVITY")) m_in.fail("expected CONNECTIVITY after OFFSETS");
          auto ct = std::string(m_in.requireToken("connectivity type"));
          g.connectivity = readIndices(size_t(b), ct, "CONNECTIVITY");
          if (a < 1) m_in.fail("OFFSETS must have at least one entry");
        } else {
          m_in.seek(save);
          readCellList(size_t(a), size_t(b), g);
        }
        haveCells = true;
      } else if (key == "CELL_TYPES") {
        int64_t n = count("cell type count");
        checkArray(size_t(n), "int", "CELL_TYPES");
        g.types.resize(size_t(n));
        each(size_t(n), "int", "CELL_TYPES", [&](size_t i, auto v) {
          if (!(v >= 0 && v <= 255)) m_in.fail("cell type " + std::to_string(v) + " out of range");
          g.types[i] = uint8_t(v);
        });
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
        each(size_t(n) * 4, m_binary ? "unsigned_char" : "float", "LOOKUP_TABLE", [](size_t, auto) {});
      } else if (key == "FIELD") {
        m_in.requireToken("field name");
        int64_t n = count("array count");
        for (int64_t i = 0; i < n; ++i) {
          auto name = std::string(m_in.requireToken("array name"));
          if (ieq(name, "METADATA")) { skipMetadata(); --i; continue; }
          int nc = int(count("components"));
          int64_t nt = count("tuples");
          auto type = std::string(m_in.requireToken("type"));
          auto values = readReals(size_t(nc) * size_t(nt), type, name.c_str());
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
  // An index read as a number: integral and within range (a fractional or
  // huge value is an error, not a silent truncation).
  template <class T>
  int64_t index(T v, const char* what) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!(v == std::floor(v)) || std::fabs(v) > 9007199254740992.0)
        m_in.fail(std::string(what) + " " + std::to_string(v) + " is not an integer index");
    } else if constexpr (std::is_same_v<T, uint64_t>) {
      if (v > uint64_t(INT64_MAX)) m_in.fail(std::string(what) + " " + std::to_string(v) + " is not an integer index");
    }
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
    auto values = readReals(tuples * size_t(nc), type, name.c_str());
    attrs->push_back({name, nc, std::move(values)});
  }

  std::vector<double> readReals(size_t n, const std::string& type, const char* what) {
    checkArray(n, type, what);
    std::vector<double> out(n);
    each(n, type, what, [&](size_t i, auto v) { out[i] = double(v); });
    return out;
  }
  std::vector<int64_t> readIndices(size_t n, const std::string& type, const char* what) {
    checkArray(n, type, what);
    std::vector<int64_t> out(n);
    each(n, type, what, [&](size_t i, auto v) { out[i] = index(v, what); });
    return out;
  }

  // The classic layout: per cell its point count, then its points. Read
  // straight into offsets and connectivity (no list of all the numbers).
  void readCellList(size_t cells, size_t size, UnstructuredGrid& g) {
    checkArray(size, "int", "CELLS");
    if (cells > size) m_in.fail("CELLS list is shorter than its " + std::to_string(cells) + " cells");
    g.offsets.assign(1, 0);
    g.offsets.reserve(cells + 1);
    g.connectivity.clear();
    if (size > cells) g.connectivity.reserve(size - cells);
    size_t p = 0, c = 0;
    int64_t left = 0;  // points still to come in cell c
    each(size, "int", "CELLS", [&](size_t, auto raw) {
      ++p;
      if (left == 0) {
        if (c == cells) m_in.fail("CELLS list size " + std::to_string(size) + " does not match its cells");
        const int64_t k = index(raw, "CELLS point count");
        if (k < 0 || uint64_t(k) > size - p)
          m_in.fail("CELLS entry " + std::to_string(c) + " has a bad point count " + std::to_string(k));
        left = k;
        if (k == 0) {
          g.offsets.push_back(int64_t(g.connectivity.size()));
          ++c;
        }
        return;
      }
      g.connectivity.push_back(index(raw, "CELLS point index"));
      if (--left == 0) {
        g.offsets.push_back(int64_t(g.connectivity.size()));
        ++c;
      }
    });
    if (c < cells) m_in.fail("CELLS list is shorter than its " + std::to_string(cells) + " cells");
  }

  // Calls put(i, value) for the n values of an array: in ASCII an int64 for
  // an integer token and a double otherwise; in binary the stored type.
  // The type, and the count (a product of header numbers: tuples x
  // components) against the bytes that could hold it, before anything is
  // allocated: a value takes at least one byte in ASCII, its size in binary.
  Stored checkArray(size_t n, const std::string& type, const char* what) {
    const Stored st = storedType(type);
    if (st == Stored::Unknown) m_in.fail("unknown data type '" + type + "' for " + what);
    const int ts = typeSize(type);
    const uint64_t room = m_in.remaining() + 1;
    if ((!m_binary || ts == 0) ? n > room : n > room / uint64_t(ts))
      m_in.fail(std::string(what) + ": " + std::to_string(n) + " values cannot fit in the rest of the file (" +
                std::to_string(m_in.remaining()) + " bytes)");
    return st;
  }

  template <class F>
  void each(size_t n, const std::string& type, const char* what, F&& put) {
    const Stored st = checkArray(n, type, what);
    const int ts = typeSize(type);
    if (!m_binary) {
      for (size_t i = 0; i < n; ++i) {
        const auto t = m_in.requireToken(what);
        int64_t v = 0;
        auto [q, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        if (ec == std::errc() && q == t.data() + t.size()) put(i, v);
        else put(i, m_in.realToken(t, what));
      }
      return;
    }
    if (st == Stored::Bit) m_in.fail(std::string("bit arrays are not supported (") + what + ")");
    // Binary data begins after the newline that ends the header line.
    if (!m_in.atLineStart()) m_in.line();
    const char* p = m_in.take(n * size_t(ts), what);
    switch (st) {
      case Stored::Char: eachBigEndian<int8_t>(p, n, put); break;
      case Stored::UChar: eachBigEndian<uint8_t>(p, n, put); break;
      case Stored::Short: eachBigEndian<int16_t>(p, n, put); break;
      case Stored::UShort: eachBigEndian<uint16_t>(p, n, put); break;
      case Stored::Int: eachBigEndian<int32_t>(p, n, put); break;
      case Stored::UInt: eachBigEndian<uint32_t>(p, n, put); break;
      case Stored::Long: eachBigEndian<int64_t>(p, n, put); break;
      case Stored::ULong: eachBigEndian<uint64_t>(p, n, put); break;
      case Stored::Float: eachBigEndian<float>(p, n, put); break;
      default: eachBigEndian<double>(p, n, put); break;
    }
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
