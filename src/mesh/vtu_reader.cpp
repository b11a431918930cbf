// VTK XML UnstructuredGrid (.vtu) reader: ascii, inline base64 binary and
// appended (raw or base64) arrays, optional zlib block compression, UInt32 or
// UInt64 headers, any integer or float type, several pieces.
#include <pugixml.hpp>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>

#include "io/input_file.hpp"
#include "mesh/byte_reader.hpp"
#include "tetvr/mesh.hpp"

namespace tetvr {
namespace {

struct Fail {
  std::string path;
  [[noreturn]] void operator()(const std::string& what) const { throw InputError(path + ": " + what); }
};

int scalarSize(const std::string& t) {
  if (t == "Int8" || t == "UInt8") return 1;
  if (t == "Int16" || t == "UInt16") return 2;
  if (t == "Int32" || t == "UInt32" || t == "Float32") return 4;
  if (t == "Int64" || t == "UInt64" || t == "Float64") return 8;
  return -1;
}

std::string base64Decode(std::string_view in, const Fail& fail, const std::string& what) {
  static int8_t table[256];
  static bool init = [] {
    std::memset(table, -1, sizeof table);
    const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (int i = 0; i < 64; ++i) table[uint8_t(a[i])] = int8_t(i);
    return true;
  }();
  (void)init;
  std::string out;
  out.reserve(in.size() * 3 / 4);
  uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    if (std::isspace(uint8_t(c))) continue;
    if (c == '=') { acc = 0; bits = 0; continue; }  // padding: ends a chunk
    int v = table[uint8_t(c)];
    if (v < 0) fail("invalid base64 character in " + what);
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(char((acc >> bits) & 0xff));
    }
  }
  return out;
}

std::string stripSpace(std::string_view s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s)
    if (!std::isspace(uint8_t(c))) o.push_back(c);
  return o;
}

class VtuParser {
 public:
  explicit VtuParser(const std::string& path) : m_fail{path}, m_path(path) {}

  // Pieces [first, first + count) only (count < 0: all); `pieces` gets how many the file has.
  UnstructuredGrid parse(int first = 0, int count = -1, int* pieces = nullptr) {
    std::string text = io::readInputFile(m_path, "VTU file");
    // Raw appended data is not XML: cut it out before parsing.
    size_t app = text.find("<AppendedData");
    if (app != std::string::npos) {
      size_t close = text.find('>', app);
      if (close == std::string::npos) m_fail("unterminated <AppendedData> tag");
      std::string tag = text.substr(app, close - app + 1);
      m_appendedRaw = tag.find("\"raw\"") != std::string::npos || tag.find("'raw'") != std::string::npos;
      size_t underscore = text.find('_', close);
      if (underscore == std::string::npos) m_fail("<AppendedData> has no '_' marker");
      if (m_appendedRaw) {
        size_t end = text.rfind("</AppendedData>");
        if (end == std::string::npos || end < underscore) end = text.size();
        m_appended = text.substr(underscore + 1, end - underscore - 1);
      } else {
        size_t end = text.find('<', underscore);
        m_appended = stripSpace(std::string_view(text).substr(underscore + 1, end - underscore - 1));
      }
      text.resize(close + 1);
      text += "</AppendedData></VTKFile>";
    }
    pugi::xml_document doc;
    auto res = doc.load_buffer(text.data(), text.size());
    if (!res) m_fail(std::string("XML error: ") + res.description() + " at byte " + std::to_string(res.offset));
    auto root = doc.child("VTKFile");
    if (!root) m_fail("no <VTKFile> element");
    if (std::string(root.attribute("type").value()) != "UnstructuredGrid")
      m_fail("VTKFile type '" + std::string(root.attribute("type").value()) + "' is not UnstructuredGrid");
    m_bigEndian = std::string(root.attribute("byte_order").value()) == "BigEndian";
    std::string ht = root.attribute("header_type").value();
    m_header64 = ht == "UInt64";
    if (!ht.empty() && ht != "UInt32" && ht != "UInt64") m_fail("unknown header_type '" + ht + "'");
    std::string comp = root.attribute("compressor").value();
    m_compressed = !comp.empty();
    if (m_compressed && comp != "vtkZLibDataCompressor")
      m_fail("compressor '" + comp + "' is not supported (only vtkZLibDataCompressor)");

    UnstructuredGrid g;
    g.source = m_path;
    auto grid = root.child("UnstructuredGrid");
    if (!grid) m_fail("no <UnstructuredGrid> element");
    int n = 0;
    for (auto piece : grid.children("Piece")) {
      if (n >= first && (count < 0 || n < first + count)) readPiece(piece, g);
      ++n;
    }
    if (!n) m_fail("no <Piece> element");
    if (pieces) *pieces = n;
    return g;
  }

 private:
  void readPiece(pugi::xml_node piece, UnstructuredGrid& g) {
    int64_t np = piece.attribute("NumberOfPoints").as_llong(-1);
    int64_t nc = piece.attribute("NumberOfCells").as_llong(-1);
    if (np < 0 || nc < 0) m_fail("Piece lacks NumberOfPoints or NumberOfCells");
    size_t base = g.pointCount();
    auto pts = piece.child("Points").child("DataArray");
    if (np > 0 && !pts) m_fail("Piece has no <Points><DataArray>");
    if (np > 0) {
      auto p = readArray(pts, size_t(np), 3, "Points");
      g.points.insert(g.points.end(), p.begin(), p.end());
    }
    pugi::xml_node conn, offs, types;
    for (auto a : piece.child("Cells").children("DataArray")) {
      std::string n = a.attribute("Name").value();
      if (n == "connectivity") conn = a;
      else if (n == "offsets") offs = a;
      else if (n == "types") types = a;
    }
    if (nc > 0 && (!conn || !offs || !types)) m_fail("<Cells> needs connectivity, offsets and types arrays");
    if (nc > 0) {
      auto o = readArray(offs, 0, 1, "offsets");
      auto t = readArray(types, size_t(nc), 1, "types");
      if (o.size() == size_t(nc) + 1 && o[0] == 0) o.erase(o.begin());
      if (o.size() != size_t(nc)) m_fail("offsets has " + std::to_string(o.size()) + " entries, expected " + std::to_string(nc));
      // (Checked in double before a conversion: a value past int64 would be undefined.)
      for (double v : o)
        if (!(v >= 0 && v <= 9.0e15)) m_fail("offsets: value " + std::to_string(v) + " outside [0, 9e15]");
      size_t total = o.empty() ? 0 : size_t(o.back());
      auto c = readArray(conn, total, 1, "connectivity");
      int64_t cbase = int64_t(g.connectivity.size());
      for (double v : c) {
        if (!(v >= -9.0e15 && v <= 9.0e15)) m_fail("connectivity: point index " + std::to_string(v) + " outside [-9e15, 9e15]");
        g.connectivity.push_back(int64_t(v) + int64_t(base));
      }
      for (size_t i = 0; i < size_t(nc); ++i) {
        if (!(t[i] >= 0 && t[i] <= 255)) m_fail("cell type " + std::to_string(t[i]) + " out of range");  // (NaN too)
        g.types.push_back(uint8_t(t[i]));
        g.offsets.push_back(cbase + int64_t(o[i]));
      }
    }
    auto readData = [&](pugi::xml_node node, std::vector<DataArray>& out, size_t tuples, const char* where) {
      for (auto a : node.children("DataArray")) {
        DataArray d;
        d.name = a.attribute("Name").value();
        d.components = std::max(1, a.attribute("NumberOfComponents").as_int(1));
        d.values = readArray(a, tuples, d.components, (std::string(where) + " '" + d.name + "'").c_str());
        // Several pieces: append to the array of the same name.
        auto it = std::find_if(out.begin(), out.end(), [&](const DataArray& x) { return x.name == d.name; });
        if (it == out.end()) out.push_back(std::move(d));
        else it->values.insert(it->values.end(), d.values.begin(), d.values.end());
      }
    };
    readData(piece.child("PointData"), g.pointData, size_t(np), "point array");
    readData(piece.child("CellData"), g.cellData, size_t(nc), "cell array");
  }

  uint64_t loadHeader(const std::string& b, size_t i) const {
    size_t hs = m_header64 ? 8 : 4;
    if ((i + 1) * hs > b.size()) m_fail("binary block header truncated");
    if (m_header64) return load<uint64_t>(b.data() + i * hs);
    return load<uint32_t>(b.data() + i * hs);
  }
  template <class T>
  T load(const char* p) const {
    T v;
    std::memcpy(&v, p, sizeof(T));
    if ((std::endian::native == std::endian::big) != m_bigEndian && sizeof(T) > 1) {
      auto* c = reinterpret_cast<unsigned char*>(&v);
      std::reverse(c, c + sizeof(T));
    }
    return v;
  }

  // Decodes one binary array's bytes from a header-prefixed (and possibly
  // compressed) block. `raw` holds the bytes when they are not base64.
  std::string decodeBlock(std::string_view encoded, bool isBase64, const std::string& what) {
    size_t hs = m_header64 ? 8 : 4;
    std::string bytes, packed;
    if (isBase64 && encoded.size() && (std::isspace(uint8_t(encoded.front())) || std::isspace(uint8_t(encoded.back())))) {
      packed = stripSpace(encoded);
      encoded = packed;
    }
    if (!isBase64) {
      bytes.assign(encoded);
    } else if (!m_compressed) {
      bytes = base64Decode(encoded, m_fail, what);  // '=' handling covers separate chunks
    } else {
      // The header and the compressed blocks are two separate base64 chunks.
      std::string first = base64Decode(encoded.substr(0, std::min(encoded.size(), ((hs + 2) / 3) * 4)), m_fail, what);
      uint64_t nb = loadHeader(first, 0);
      if (nb > encoded.size()) m_fail(what + ": compressed block count " + std::to_string(nb) + " beyond the data");
      size_t hlen = size_t(3 + nb) * hs, hchars = ((hlen + 2) / 3) * 4;
      if (hchars > encoded.size()) m_fail(what + ": compressed header truncated");
      std::string head = base64Decode(encoded.substr(0, hchars), m_fail, what);
      std::string rest = base64Decode(encoded.substr(hchars), m_fail, what);
      head.resize(hlen);
      bytes = head + rest;
    }
    if (!m_compressed) {
      const uint64_t n = loadHeader(bytes, 0);
      if (n > bytes.size() - hs)  // (no overflow: loadHeader checked bytes.size() >= hs)
        m_fail(what + ": binary block says " + std::to_string(n) + " bytes, only " + std::to_string(bytes.size() - hs) + " present");
      return bytes.substr(hs, size_t(n));
    }
    // Every size from the file is checked against the bytes present before
    // anything is allocated, in arithmetic that cannot wrap.
    const uint64_t nb = loadHeader(bytes, 0), bs = loadHeader(bytes, 1), last = loadHeader(bytes, 2);
    if (nb > bytes.size() / hs) m_fail(what + ": compressed block count " + std::to_string(nb) + " beyond the data");
    if (last > bs) m_fail(what + ": last block of " + std::to_string(last) + " bytes, larger than the block size " + std::to_string(bs));
    size_t pos = size_t(3 + nb) * hs;
    if (pos > bytes.size()) m_fail(what + ": compressed header truncated");
    // zlib expands at most 1032:1: a block's size cannot exceed that of its compressed bytes.
    constexpr uint64_t kMaxRatio = 1032;
    uint64_t total = 0;
    {
      size_t at = pos;
      for (uint64_t i = 0; i < nb; ++i) {
        const uint64_t cs = loadHeader(bytes, size_t(3 + i));
        const uint64_t us = (i + 1 == nb && last) ? last : bs;
        if (cs > bytes.size() - at) m_fail(what + ": compressed block " + std::to_string(i) + " truncated");
        if (us > kMaxRatio * cs + 64)
          m_fail(what + ": compressed block " + std::to_string(i) + " claims " + std::to_string(us) + " bytes from " +
                 std::to_string(cs) + " compressed");
        at += size_t(cs);
        total += us;  // <= nb * 2^32 * ... bounded by the ratio check above: no wrap
      }
    }
    std::string out;
    out.resize(size_t(total));
    size_t o = 0;
    for (uint64_t i = 0; i < nb; ++i) {
      const uint64_t cs = loadHeader(bytes, size_t(3 + i));
      const uint64_t us = (i + 1 == nb && last) ? last : bs;
      uLongf dest = uLongf(us);
      int rc = uncompress(reinterpret_cast<Bytef*>(out.data() + o), &dest,
                          reinterpret_cast<const Bytef*>(bytes.data() + pos), uLong(cs));
      if (rc != Z_OK || dest != us)
        m_fail(what + ": corrupt zlib block " + std::to_string(i) + " (" + (rc == Z_OK ? "wrong size" : zError(rc)) + ")");
      pos += size_t(cs);
      o += size_t(us);
    }
    return out;
  }

  // Reads a DataArray into doubles; `tuples` 0 means "whatever is there".
  std::vector<double> readArray(pugi::xml_node a, size_t tuples, int comps, const std::string& what) {
    std::string type = a.attribute("type").value();
    int ts = scalarSize(type);
    if (ts < 0) m_fail(what + ": unknown DataArray type '" + type + "'");
    std::string format = a.attribute("format").value();
    std::vector<double> out;
    size_t expect = tuples * size_t(comps);
    if (format == "ascii") {
      std::string_view t = a.child_value();
      const char* p = t.data();
      const char* e = p + t.size();
      while (true) {
        while (p < e && std::isspace(uint8_t(*p))) ++p;
        if (p >= e) break;
        double v;
        auto [q, ec] = std::from_chars(p, e, v);
        if (ec != std::errc()) {
          char* end = nullptr;
          std::string tok(p, std::find_if(p, e, [](char c) { return std::isspace(uint8_t(c)); }));
          v = std::strtod(tok.c_str(), &end);
          if (end != tok.c_str() + tok.size()) m_fail(what + ": bad ascii value '" + tok.substr(0, 30) + "'");
          q = p + tok.size();
        }
        out.push_back(v);
        p = q;
      }
    } else {
      std::string bytes;
      if (format == "binary") {
        bytes = decodeBlock(a.child_value(), true, what);
      } else if (format == "appended") {
        auto off = a.attribute("offset");
        if (!off) m_fail(what + ": appended array without offset");
        const std::string ov = off.value();
        if (ov.empty() || ov.find_first_not_of("0123456789 ") != std::string::npos)
          m_fail(what + ": appended offset '" + ov.substr(0, 30) + "' is not a non-negative integer");
        size_t o = size_t(off.as_ullong());
        if (o > m_appended.size()) m_fail(what + ": appended offset " + std::to_string(o) + " beyond the data");
        bytes = decodeBlock(std::string_view(m_appended).substr(o), !m_appendedRaw, what);
      } else {
        m_fail(what + ": unknown format '" + format + "'");
      }
      size_t n = bytes.size() / size_t(ts);
      out.resize(n);
      const char* p = bytes.data();
      for (size_t i = 0; i < n; ++i, p += ts) {
        if (type == "Float32") out[i] = load<float>(p);
        else if (type == "Float64") out[i] = load<double>(p);
        else if (type == "Int8") out[i] = int8_t(*p);
        else if (type == "UInt8") out[i] = uint8_t(*p);
        else if (type == "Int16") out[i] = load<int16_t>(p);
        else if (type == "UInt16") out[i] = load<uint16_t>(p);
        else if (type == "Int32") out[i] = load<int32_t>(p);
        else if (type == "UInt32") out[i] = load<uint32_t>(p);
        else if (type == "Int64") out[i] = double(load<int64_t>(p));
        else out[i] = double(load<uint64_t>(p));
      }
    }
    if (expect && out.size() < expect)
      m_fail(what + ": has " + std::to_string(out.size()) + " values, expected " + std::to_string(expect) + " (truncated?)");
    if (expect) out.resize(expect);
    return out;
  }

  Fail m_fail;
  std::string m_path, m_appended;
  bool m_appendedRaw = false, m_bigEndian = false, m_header64 = false, m_compressed = false;
};

}  // namespace

UnstructuredGrid readVtu(const std::string& path) {
  UnstructuredGrid g = VtuParser(path).parse();
  g.validate();
  return g;
}

UnstructuredGrid readVtuPieces(const std::string& path, int first, int count, int* pieces) {
  UnstructuredGrid g = VtuParser(path).parse(first, count, pieces);
  g.validate();
  return g;
}

}  // namespace tetvr
