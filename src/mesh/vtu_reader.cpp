// VTK XML UnstructuredGrid (.vtu) reader: ascii, inline base64 binary and
// appended (raw or base64) arrays, optional zlib block compression, UInt32 or
// UInt64 headers, any integer or float type, several pieces.
//
// The file is mapped, not copied. pugixml parses the XML header only (the
// text before <AppendedData>, or the whole file in place when the data are
// inline); the bulk is described in place (mesh/vtu_arrays.hpp) and decoded
// on all threads straight into the grid's arrays, and the mapping is let go
// before the grid is validated.
#include <pugixml.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "mesh/base64.hpp"
#include "io/input_file.hpp"
#include "mesh/byte_reader.hpp"
#include "mesh/vtu_arrays.hpp"
#include "mesh/vtu_share.hpp"
#include "render/worker_pool.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/renderer.hpp"

namespace tetvr {
namespace {

using mesh::ArrayJob;
using mesh::EncodedArray;
using mesh::ValueSink;

struct Fail {
  std::string path;
  [[noreturn]] void operator()(const std::string& what) const { throw InputError(path + ": " + what); }
};

bool isSpace(char c) { return std::isspace(uint8_t(c)) != 0; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

// One DataArray of one piece, and the grid array its values go to.
struct Entry {
  pugi::xml_node node;
  std::string what;
  ValueSink::Kind kind;
  size_t job = 0;  // its ArrayJob
};

struct PieceEntries {
  int64_t np = 0, nc = 0;
  int points = -1, connectivity = -1, offsets = -1, types = -1;  // entries
  size_t offsetValues = 0, connectivityValues = 0;  // as stored
  std::vector<std::pair<int, size_t>> pointData, cellData;  // entry, index in the grid's arrays
};

class VtuParser {
 public:
  // `polyData`: a .vtp, its <Polys> as the cells (VTK_POLYGON each; surface/vtp_polys.hpp).
  explicit VtuParser(const std::string& path, bool polyData = false)
      : m_fail{path}, m_path(path), m_polyData(polyData), m_kind(polyData ? "PolyData" : "UnstructuredGrid") {}

  // Pieces [first, first + count) only (count < 0: all); `pieces` gets how many the file has.
  UnstructuredGrid parse(int first = 0, int count = -1, int* pieces = nullptr) {
    pugi::xml_document doc;
    auto grid = open(doc);
    UnstructuredGrid g;
    g.source = m_path;
    int n = 0;
    std::vector<PieceEntries> chosen;
    for (auto piece : grid.children("Piece")) {
      if (n >= first && (count < 0 || n < first + count)) chosen.push_back(collect(piece, g));
      ++n;
    }
    if (!n) m_fail("no <Piece> element");
    if (pieces) *pieces = n;
    locate();
    assemble(chosen, g);
    return g;
  }

  // The header alone: how many pieces, and whether a one-piece file can be
  // read in shares (every array binary: its blocks can be found without
  // decoding the rest; ascii values would have to be parsed whole).
  mesh::VtuLayout probe() {
    pugi::xml_document doc;
    auto grid = open(doc);
    mesh::VtuLayout out;
    for (auto piece : grid.children("Piece")) {
      (void)piece;
      ++out.pieces;
    }
    if (!out.pieces) m_fail("no <Piece> element");
    out.shareable = true;
    for (auto piece : grid.children("Piece"))
      for (const char* section : {"Points", "Cells", "PointData", "CellData"})
        for (auto a : piece.child(section).children("DataArray"))
          if (std::string(a.attribute("format").value()) == "ascii" && out.shareable)
            out.shareable = false, out.why = "its array '" + std::string(a.attribute("Name").value()) + "' is ascii";
    return out;
  }

  // Cells [N part / parts, N (part + 1) / parts) of a one-piece file and
  // the points they use: only the blocks that hold them are decoded.
  mesh::VtuShare parseShare(int part, int parts);

 private:
  // Maps the file, parses its header and checks the root: the <UnstructuredGrid> (or <PolyData>).
  pugi::xml_node open(pugi::xml_document& doc) {
    m_file = mesh::MappedFile(m_path);
    m_text = m_file.view();
    parseHeader(doc);
    auto root = doc.child("VTKFile");
    if (!root) m_fail("no <VTKFile> element");
    if (std::string(root.attribute("type").value()) != m_kind)
      m_fail("VTKFile type '" + std::string(root.attribute("type").value()) + "' is not " + m_kind);
    m_bigEndian = std::string(root.attribute("byte_order").value()) == "BigEndian";
    std::string ht = root.attribute("header_type").value();
    m_header64 = ht == "UInt64";
    if (!ht.empty() && ht != "UInt32" && ht != "UInt64") m_fail("unknown header_type '" + ht + "'");
    std::string comp = root.attribute("compressor").value();
    m_compressed = !comp.empty();
    if (m_compressed && comp != "vtkZLibDataCompressor")
      m_fail("compressor '" + comp + "' is not supported (only vtkZLibDataCompressor)");
    auto grid = root.child(m_kind.c_str());
    if (!grid) m_fail("no <" + m_kind + "> element");
    return grid;
  }

  // Raw appended data is not XML: the header before it is parsed alone.
  void parseHeader(pugi::xml_document& doc) {
    const size_t app = m_text.find("<AppendedData");
    pugi::xml_parse_result res;
    if (app == std::string_view::npos) {
      res = doc.load_buffer_inplace(m_file.data(), m_file.size());
    } else {
      const size_t close = m_text.find('>', app);
      if (close == std::string_view::npos) m_fail("unterminated <AppendedData> tag");
      const std::string_view tag = m_text.substr(app, close - app + 1);
      m_appendedRaw = tag.find("\"raw\"") != std::string_view::npos || tag.find("'raw'") != std::string_view::npos;
      const size_t underscore = m_text.find('_', close);
      if (underscore == std::string_view::npos) m_fail("<AppendedData> has no '_' marker");
      size_t end;
      if (m_appendedRaw) {
        end = m_text.rfind("</AppendedData>");
        if (end == std::string_view::npos || end < underscore) end = m_text.size();
      } else {
        end = m_text.find('<', underscore);
        if (end == std::string_view::npos) end = m_text.size();
      }
      m_appendedAt = underscore + 1;
      m_appended = m_text.substr(m_appendedAt, end - m_appendedAt);
      if (!m_appendedRaw) {
        // Offsets count characters without whitespace (VTK writes none inside).
        m_appended = trim(m_appended);
        if (std::find_if(m_appended.begin(), m_appended.end(), isSpace) != m_appended.end()) {
          m_appendedPacked.reserve(m_appended.size());
          for (char c : m_appended)
            if (!isSpace(c)) m_appendedPacked.push_back(c);
          m_appended = m_appendedPacked;
        }
      }
      m_header.assign(m_text.substr(0, close + 1));
      m_header += "</AppendedData></VTKFile>";
      res = doc.load_buffer_inplace(m_header.data(), m_header.size());
    }
    if (!res) m_fail(std::string("XML error: ") + res.description() + " at byte " + std::to_string(res.offset));
  }

  int add(pugi::xml_node node, std::string what, ValueSink::Kind kind) {
    m_entries.push_back({node, std::move(what), kind});
    return int(m_entries.size() - 1);
  }

  PieceEntries collect(pugi::xml_node piece, UnstructuredGrid& g) {
    PieceEntries p;
    p.np = piece.attribute("NumberOfPoints").as_llong(-1);
    p.nc = piece.attribute(m_polyData ? "NumberOfPolys" : "NumberOfCells").as_llong(m_polyData ? 0 : -1);
    if (p.np < 0 || p.nc < 0) m_fail(std::string("Piece lacks NumberOfPoints or ") + (m_polyData ? "has a negative NumberOfPolys" : "NumberOfCells"));
    if (m_polyData && piece.attribute("NumberOfStrips").as_llong(0) != 0)
      m_fail("triangle strips are not supported (ParaView's Triangulate filter turns them into polygons)");
    auto pts = piece.child("Points").child("DataArray");
    if (p.np > 0 && !pts) m_fail("Piece has no <Points><DataArray>");
    if (p.np > 0) p.points = add(pts, "Points", ValueSink::Kind::Double);
    pugi::xml_node conn, offs, types;
    const char* cells = m_polyData ? "Polys" : "Cells";
    for (auto a : piece.child(cells).children("DataArray")) {
      std::string n = a.attribute("Name").value();
      if (n == "connectivity") conn = a;
      else if (n == "offsets") offs = a;
      else if (n == "types") types = a;
    }
    if (p.nc > 0 && m_polyData && (!conn || !offs)) m_fail("<Polys> needs connectivity and offsets arrays");
    if (p.nc > 0 && !m_polyData && (!conn || !offs || !types)) m_fail("<Cells> needs connectivity, offsets and types arrays");
    if (p.nc > 0) {  // in the file's order: the first bad one is the one reported
      for (auto a : piece.child(cells).children("DataArray")) {
        if (a == conn) p.connectivity = add(conn, "connectivity", ValueSink::Kind::Int64);
        else if (a == offs) p.offsets = add(offs, "offsets", ValueSink::Kind::Int64);
        else if (a == types && !m_polyData) p.types = add(types, "types", ValueSink::Kind::Byte);
      }
    }
    auto data = [&](pugi::xml_node node, std::vector<DataArray>& arrays, auto& out, const char* where) {
      for (auto a : node.children("DataArray")) {
        const std::string name = a.attribute("Name").value();
        const int comps = std::max(1, a.attribute("NumberOfComponents").as_int(1));
        // Several pieces: appended to the array of the same name.
        auto it = std::find_if(arrays.begin(), arrays.end(), [&](const DataArray& x) { return x.name == name; });
        if (it == arrays.end()) {
          arrays.push_back({name, comps, {}});
          it = arrays.end() - 1;
        }
        out.push_back({add(a, std::string(where) + " '" + name + "'", ValueSink::Kind::Double), size_t(it - arrays.begin())});
      }
    };
    data(piece.child("PointData"), g.pointData, p.pointData, "point array");
    data(piece.child("CellData"), g.cellData, p.cellData, "cell array");
    return p;
  }

  // Finds every entry's bytes, decodes the base64 ones (all threads) and
  // reads each array's header: afterwards each job knows its value count.
  void locate() {
    m_jobs.resize(m_entries.size());
    std::vector<std::pair<size_t, mesh::Base64Plan>> plans;  // job, plan
    std::vector<std::string_view> texts;
    for (size_t e = 0; e < m_entries.size(); ++e) {
      Entry& en = m_entries[e];
      en.job = e;
      ArrayJob& job = m_jobs[e];
      job.source.what = en.what;
      const std::string type = en.node.attribute("type").value();
      if (!mesh::parseScalar(type, job.source.type)) m_fail(en.what + ": unknown DataArray type '" + type + "'");
      const std::string format = en.node.attribute("format").value();
      if (format == "ascii") {
        readAscii(en, job);
      } else if (format == "binary") {
        std::string_view t = trim(en.node.child_value());
        job.source.where = "inline data at byte " + std::to_string(fileOffset(t.data()));
        const bool spaced = std::find_if(t.begin(), t.end(), isSpace) != t.end();
        if (m_lazy && !spaced) {
          describeBase64(job, t);
          continue;
        }
        if (spaced) t = packed(t);
        plans.emplace_back(e, plan(t, en.what));
        texts.push_back(t);
      } else if (format == "appended") {
        const size_t o = appendedOffset(en);
        job.source.where = "appended data at byte " + std::to_string(m_appendedAt + o);
        if (m_appendedRaw) {
          describe(job, reinterpret_cast<const uint8_t*>(m_appended.data()) + o, m_appended.size() - o);
        } else {
          std::string_view t = m_appended.substr(o);
          t = t.substr(0, base64Extent(t, en.what));
          if (m_lazy) {
            describeBase64(job, t);
            continue;
          }
          plans.emplace_back(e, plan(t, en.what));
          texts.push_back(t);
        }
      } else {
        m_fail(en.what + ": unknown format '" + format + "'");
      }
    }
    if (plans.empty()) {
      if (!m_lazy) m_appendedPacked = std::string();
      return;
    }
    // Base64: every segment of every array is a task.
    std::vector<std::pair<size_t, size_t>> segments;  // plan, segment
    for (size_t p = 0; p < plans.size(); ++p) {
      m_jobs[plans[p].first].owned.resize(plans[p].second.bytes);
      for (size_t s = 0; s < plans[p].second.segments.size(); ++s) segments.emplace_back(p, s);
    }
    auto bad = std::make_unique<std::atomic<bool>[]>(plans.size());
    std::atomic<size_t> next{0};
    auto work = [&](int) {
      for (size_t k; (k = next.fetch_add(1)) < segments.size();) {
        const auto [p, s] = segments[k];
        if (!mesh::decodeBase64Segment(texts[p], plans[p].second.segments[s], m_jobs[plans[p].first].owned.data()))
          bad[p] = true;
      }
    };
    const int T = std::max(1, std::min<int>(threads(), int(segments.size())));
    if (T == 1) work(0);
    else render::WorkerPool(T).run(work);
    for (size_t p = 0; p < plans.size(); ++p) {
      ArrayJob& job = m_jobs[plans[p].first];
      if (bad[p]) m_fail("invalid base64 character in " + job.source.what);
      describe(job, job.owned.data(), job.owned.size());
    }
    if (!m_lazy) m_appendedPacked = std::string();
  }

  // A base64 array left encoded (a share decodes only the characters its
  // values need, vtu_arrays.hpp): its header decoded here, and where its
  // data begin in the text. VTK encodes a compressed array's header as a
  // chunk of its own (and an uncompressed one's header with its data, or
  // apart): a header chunk ends in padding or holds a multiple of 3 bytes.
  void describeBase64(ArrayJob& job, std::string_view t) {
    const std::string& what = job.source.what;
    const size_t hs = headerSize();
    size_t hlen = hs;
    if (m_compressed) {
      const size_t room = t.size() / 4 * 3 + 3;
      const uint64_t nb = loadHeader(decodePrefix(t, hs, what).data(), hs, 0, what);
      if (nb > room / hs) m_fail(what + ": compressed block count " + std::to_string(nb) + " beyond the data, " + job.source.where);
      hlen = size_t(3 + nb) * hs;
    }
    const std::vector<uint8_t> head = decodePrefix(t, hlen, what);
    const size_t hchars = (hlen + 2) / 3 * 4;
    const bool apart = hlen % 3 == 0 || t[hchars - 1] == '=';
    const std::string_view data = apart ? t.substr(hchars) : t;
    const size_t skip = apart ? 0 : hlen;
    // Decoded bytes of `data` from its length and padding (not a scan).
    const size_t len = data.size();
    if (len % 4 == 1) m_fail("invalid base64 character in " + what);
    size_t decoded = len / 4 * 3 + (len % 4 ? len % 4 - 1 : 0);
    if (len % 4 == 0 && len && data[len - 1] == '=') decoded -= (data[len - 2] == '=') ? 2 : 1;
    const size_t avail = decoded > skip ? decoded - skip : 0;
    describe(job, head.data(), hlen + avail);  // (reads the header alone; the data's size is checked against avail)
    job.source.bytes = nullptr;
    job.source.text64 = data;
    job.source.skip64 = skip;
  }

  std::vector<uint8_t> decodePrefix(std::string_view t, size_t bytes, const std::string& what) const {
    const size_t chars = (bytes + 2) / 3 * 4;
    if (chars > t.size()) m_fail(what + ": binary block header truncated");
    auto p = mesh::planBase64(t.substr(0, chars));
    std::vector<uint8_t> out(p.bytes);
    for (auto& s : p.segments)
      if (!mesh::decodeBase64Segment(t, s, out.data())) m_fail("invalid base64 character in " + what);
    if (p.badAt != SIZE_MAX || out.size() < bytes) m_fail("invalid base64 character in " + what);
    return out;
  }

  mesh::Base64Plan plan(std::string_view t, const std::string& what) {
    mesh::Base64Plan p = mesh::planBase64(t);
    if (p.badAt != SIZE_MAX) m_fail("invalid base64 character in " + what);
    return p;
  }

  std::string_view packed(std::string_view t) {
    m_packed.emplace_back();
    std::string& s = m_packed.back();
    s.reserve(t.size());
    for (char c : t)
      if (!isSpace(c)) s.push_back(c);
    return s;
  }

  size_t fileOffset(const char* p) const {
    if (p >= m_text.data() && p <= m_text.data() + m_text.size()) return size_t(p - m_text.data());
    if (p >= m_header.data() && p <= m_header.data() + m_header.size()) return size_t(p - m_header.data());
    return 0;
  }

  size_t appendedOffset(const Entry& en) {
    auto off = en.node.attribute("offset");
    if (!off) m_fail(en.what + ": appended array without offset");
    const std::string ov = off.value();
    if (ov.empty() || ov.find_first_not_of("0123456789 ") != std::string::npos)
      m_fail(en.what + ": appended offset '" + ov.substr(0, 30) + "' is not a non-negative integer");
    const size_t o = size_t(off.as_ullong());
    if (o > m_appended.size()) m_fail(en.what + ": appended offset " + std::to_string(o) + " beyond the data");
    return o;
  }

  size_t headerSize() const { return m_header64 ? 8 : 4; }

  uint64_t loadHeader(const uint8_t* b, size_t size, size_t i, const std::string& what) const {
    const size_t hs = headerSize();
    if ((i + 1) * hs > size) m_fail(what + ": binary block header truncated");
    uint64_t v = 0;
    if (m_header64) {
      std::memcpy(&v, b + i * hs, 8);
      if (swap()) v = __builtin_bswap64(v);
    } else {
      uint32_t u;
      std::memcpy(&u, b + i * hs, 4);
      v = swap() ? __builtin_bswap32(u) : u;
    }
    return v;
  }
  bool swap() const { return (std::endian::native == std::endian::big) != m_bigEndian; }

  // How many characters of appended base64 one array takes: its header
  // (VTK encodes a compressed array's header as a chunk of its own) and
  // its data, from the sizes the header gives.
  size_t base64Extent(std::string_view t, const std::string& what) {
    const size_t hs = headerSize();
    const size_t room = t.size() / 4 * 3 + 3;
    if (!m_compressed) {
      const auto head = decodePrefix(t, hs, what);
      const uint64_t n = loadHeader(head.data(), head.size(), 0, what);
      if (n > room) m_fail(what + ": binary block says " + std::to_string(n) + " bytes, beyond the data");
      const size_t chars = (hs + 2) / 3 * 4;
      if (t[chars - 1] == '=') return std::min(t.size(), chars + (size_t(n) + 2) / 3 * 4);  // two chunks
      return std::min(t.size(), (hs + size_t(n) + 2) / 3 * 4);
    }
    const uint64_t nb = loadHeader(decodePrefix(t, hs, what).data(), hs, 0, what);
    if (nb > room / hs) m_fail(what + ": compressed block count " + std::to_string(nb) + " beyond the data");
    const size_t hlen = size_t(3 + nb) * hs;
    const auto head = decodePrefix(t, hlen, what);
    uint64_t total = 0;
    for (uint64_t i = 0; i < nb; ++i) {
      const uint64_t cs = loadHeader(head.data(), head.size(), size_t(3 + i), what);
      if (cs > room) m_fail(what + ": compressed block " + std::to_string(i) + " truncated");
      total += cs;
    }
    if (total > room) m_fail(what + ": compressed blocks truncated");
    const size_t hchars = (hlen + 2) / 3 * 4;
    if (hlen % 3 == 0 || t[hchars - 1] == '=') return std::min(t.size(), hchars + (size_t(total) + 2) / 3 * 4);
    return std::min(t.size(), (hlen + size_t(total) + 2) / 3 * 4);
  }

  // Reads one array's header from its bytes (`size`: what is there up to
  // the end of the data) and fills in the job's source. Every size from the
  // file is checked against the bytes present before anything is
  // allocated, in arithmetic that cannot wrap.
  void describe(ArrayJob& job, const uint8_t* b, size_t size) {
    EncodedArray& a = job.source;
    const std::string& what = a.what;
    // The checks' messages say where the array's data are.
    auto fail = [&](const std::string& m) { m_fail(m + ", " + a.where); };
    const size_t hs = headerSize(), ts = mesh::scalarBytes(a.type);
    a.swap = swap();
    if (!m_compressed) {
      const uint64_t n = loadHeader(b, size, 0, what);
      if (n > size - hs)  // (no overflow: loadHeader checked size >= hs)
        fail(what + ": binary block says " + std::to_string(n) + " bytes, only " + std::to_string(size - hs) + " present");
      a.bytes = b + hs;
      a.size = size_t(n);
      a.values = a.size / ts;
      return;
    }
    const uint64_t nb = loadHeader(b, size, 0, what), bs = loadHeader(b, size, 1, what), last = loadHeader(b, size, 2, what);
    if (nb > size / hs) fail(what + ": compressed block count " + std::to_string(nb) + " beyond the data");
    if (last > bs) fail(what + ": last block of " + std::to_string(last) + " bytes, larger than the block size " + std::to_string(bs));
    const size_t pos = size_t(3 + nb) * hs;
    if (pos > size) fail(what + ": compressed header truncated");
    // zlib expands at most 1032:1: a block's size cannot exceed that of its compressed bytes.
    constexpr uint64_t kMaxRatio = 1032;
    a.bytes = b + pos;
    a.blocks.resize(size_t(nb));
    size_t at = 0;
    uint64_t total = 0;
    for (uint64_t i = 0; i < nb; ++i) {
      const uint64_t cs = loadHeader(b, size, size_t(3 + i), what);
      const uint64_t us = (i + 1 == nb && last) ? last : bs;
      if (cs > size - pos - at) fail(what + ": compressed block " + std::to_string(i) + " truncated");
      if (us > kMaxRatio * cs + 64)
        fail(what + ": compressed block " + std::to_string(i) + " claims " + std::to_string(us) + " bytes from " +
               std::to_string(cs) + " compressed");
      a.blocks[size_t(i)] = {at, size_t(cs), size_t(total), size_t(us)};
      at += size_t(cs);
      total += us;  // bounded by the ratio check above: no wrap
    }
    a.size = at;
    a.values = size_t(total) / ts;
  }

  void readAscii(const Entry& en, ArrayJob& job) {
    std::string_view t = en.node.child_value();
    const char* p = t.data();
    const char* e = p + t.size();
    std::vector<double> out;
    while (true) {
      while (p < e && isSpace(*p)) ++p;
      if (p >= e) break;
      double v;
      auto [q, ec] = std::from_chars(p, e, v);
      if (ec != std::errc() || (q < e && !isSpace(*q))) {
        char* end = nullptr;
        std::string tok(p, std::find_if(p, e, isSpace));
        v = std::strtod(tok.c_str(), &end);
        if (end != tok.c_str() + tok.size()) m_fail(en.what + ": bad ascii value '" + tok.substr(0, 30) + "'");
        q = p + tok.size();
      }
      out.push_back(v);
      p = q;
    }
    job.owned.resize(out.size() * sizeof(double));
    if (!out.empty()) std::memcpy(job.owned.data(), out.data(), job.owned.size());
    job.source.type = mesh::Scalar::Float64;
    job.source.swap = false;
    job.source.bytes = job.owned.data();
    job.source.size = job.owned.size();
    job.source.values = out.size();
    job.source.where = "ascii data at byte " + std::to_string(fileOffset(t.data()));
  }

  // At least `expect` values (the rest are ignored).
  void need(const ArrayJob& job, size_t expect) const {
    if (job.source.values < expect)
      m_fail(job.source.what + ": has " + std::to_string(job.source.values) + " values, expected " + std::to_string(expect) +
             " (truncated?), " + job.source.where);
  }

  static int threads() { return defaultThreadCount(); }

  // Sizes the grid's arrays for the chosen pieces, decodes every array into
  // them, then fixes up what depends on decoded values (offsets, and the
  // connectivity's length, which the offsets give).
  void assemble(std::vector<PieceEntries>& pieces, UnstructuredGrid& g) {
    size_t np = 0, nc = 0, offs = 0, conn = 0;
    std::vector<size_t> pointTotals(g.pointData.size()), cellTotals(g.cellData.size());
    for (auto& p : pieces) {
      if (p.points >= 0) need(m_jobs[size_t(p.points)], size_t(p.np) * 3);
      if (p.nc > 0) {
        if (p.types >= 0) need(m_jobs[size_t(p.types)], size_t(p.nc));
        offs += m_jobs[size_t(p.offsets)].source.values;
        conn += m_jobs[size_t(p.connectivity)].source.values;
      }
      for (auto [e, i] : p.pointData) {
        const size_t want = size_t(p.np) * size_t(g.pointData[i].components);
        need(m_jobs[size_t(e)], want);
        pointTotals[i] += want;
      }
      for (auto [e, i] : p.cellData) {
        const size_t want = size_t(p.nc) * size_t(g.cellData[i].components);
        need(m_jobs[size_t(e)], want);
        cellTotals[i] += want;
      }
      np += size_t(p.np);
      nc += size_t(p.nc);
    }
    g.points.resize(3 * np);
    g.types.resize(nc);
    g.offsets.resize(1 + offs);
    g.connectivity.resize(conn);
    for (size_t i = 0; i < g.pointData.size(); ++i) g.pointData[i].values.resize(pointTotals[i]);
    for (size_t i = 0; i < g.cellData.size(); ++i) g.cellData[i].values.resize(cellTotals[i]);
    // Where each piece's values go.
    size_t pointAt = 0, cellAt = 0, offsAt = 1, connAt = 0;
    std::vector<size_t> pointDataAt(g.pointData.size()), cellDataAt(g.cellData.size());
    for (auto& p : pieces) {
      auto sink = [&](int e, void* data, size_t count, int64_t add = 0) {
        m_jobs[size_t(e)].sink = {m_entries[size_t(e)].kind, data, count, add};
      };
      if (p.points >= 0) sink(p.points, g.points.data() + 3 * pointAt, 3 * size_t(p.np));
      if (p.nc > 0) {
        if (p.types >= 0) sink(p.types, g.types.data() + cellAt, size_t(p.nc));
        else std::fill_n(g.types.data() + cellAt, size_t(p.nc), uint8_t(CellType::Polygon));
        const size_t no = m_jobs[size_t(p.offsets)].source.values, nk = m_jobs[size_t(p.connectivity)].source.values;
        p.offsetValues = no;
        p.connectivityValues = nk;
        sink(p.offsets, g.offsets.data() + offsAt, no);
        sink(p.connectivity, g.connectivity.data() + connAt, nk, int64_t(pointAt));
        offsAt += no;
        connAt += nk;
      }
      for (auto [e, i] : p.pointData) {
        const size_t want = size_t(p.np) * size_t(g.pointData[i].components);
        sink(e, g.pointData[i].values.data() + pointDataAt[i], want);
        pointDataAt[i] += want;
      }
      for (auto [e, i] : p.cellData) {
        const size_t want = size_t(p.nc) * size_t(g.cellData[i].components);
        sink(e, g.cellData[i].values.data() + cellDataAt[i], want);
        cellDataAt[i] += want;
      }
      pointAt += size_t(p.np);
      cellAt += size_t(p.nc);
    }
    mesh::decodeArrays(m_jobs, threads(), m_path);
    // The input is no longer needed: give it back before the grid is checked.
    m_jobs.clear();
    m_file.release();
    m_header = std::string();
    fixOffsets(pieces, g);
  }

  // Each piece's offsets (nc of them, or nc + 1 from a leading 0) become
  // the grid's, shifted past the pieces before; its connectivity is cut to
  // what its last offset uses and moved up behind theirs.
  void fixOffsets(const std::vector<PieceEntries>& pieces, UnstructuredGrid& g) {
    size_t read = 1, write = 1, connRead = 0, connWrite = 0;
    for (auto& p : pieces) {
      if (p.nc <= 0) continue;
      const size_t nc = size_t(p.nc);
      const size_t n = p.offsetValues, k = p.connectivityValues;
      int64_t* o = g.offsets.data() + read;
      size_t skip = 0;
      if (n == nc + 1 && o[0] == 0) skip = 1;
      if (n - skip != nc) m_fail("offsets has " + std::to_string(n - skip) + " entries, expected " + std::to_string(nc));
      const int64_t lastOffset = nc ? o[skip + nc - 1] : 0;
      const size_t total = size_t(std::max<int64_t>(0, lastOffset));
      if (k < total)
        m_fail("connectivity: has " + std::to_string(k) + " values, expected " + std::to_string(total) + " (truncated?)");
      const int64_t base = int64_t(connWrite);
      for (size_t i = 0; i < nc; ++i) {
        const int64_t v = o[skip + i];
        g.offsets[write + i] = v >= 0 && v <= INT64_MAX - base ? v + base : v;
      }
      if (connWrite != connRead)
        std::memmove(g.connectivity.data() + connWrite, g.connectivity.data() + connRead, total * sizeof(int64_t));
      read += n;
      write += nc;
      connRead += k;
      connWrite += total;
    }
    g.offsets.resize(write);
    g.connectivity.resize(connWrite);
  }

  Fail m_fail;
  std::string m_path;
  mesh::MappedFile m_file;
  std::string_view m_text, m_appended;
  std::string m_header, m_appendedPacked;
  std::vector<std::string> m_packed;
  size_t m_appendedAt = 0;
  std::vector<Entry> m_entries;
  std::vector<ArrayJob> m_jobs;
  bool m_appendedRaw = false, m_bigEndian = false, m_header64 = false, m_compressed = false;
  bool m_lazy = false;  // base64 left encoded (parseShare)
  bool m_polyData = false;
  std::string m_kind;
};

mesh::VtuShare VtuParser::parseShare(int part, int parts) {
  pugi::xml_document doc;
  auto grid = open(doc);
  mesh::VtuShare out;
  UnstructuredGrid& g = out.grid;
  g.source = m_path;
  auto piece = grid.child("Piece");
  if (!piece) m_fail("no <Piece> element");
  if (piece.next_sibling("Piece")) m_fail("a file of several pieces is read piece by piece, not in shares");
  PieceEntries p = collect(piece, g);
  m_lazy = true;
  locate();
  // Base64 arrays with whitespace inside were decoded whole (locate): their
  // bytes must outlive the rounds below, which would free them after the first.
  std::vector<std::vector<uint8_t>> decoded;
  for (ArrayJob& j : m_jobs) decoded.push_back(std::move(j.owned));
  const size_t np = size_t(p.np), nc = size_t(p.nc);
  out.points = np, out.cells = nc;
  auto round = [&] {  // decodes what the sinks select, then clears them
    mesh::decodeArrays(m_jobs, threads(), m_path);
    for (ArrayJob& j : m_jobs) j.sink = ValueSink{};
  };
  auto select = [&](int e, void* data, size_t first, size_t count, const std::vector<uint64_t>* pick = nullptr,
                    int components = 1) {
    ValueSink& s = m_jobs[size_t(e)].sink;
    s = {m_entries[size_t(e)].kind, data, count, 0};
    s.first = first, s.pick = pick, s.components = components;
  };
  // The checks of a whole read (assemble, fixOffsets), from the headers.
  if (p.points >= 0) need(m_jobs[size_t(p.points)], 3 * np);
  size_t skip = 0;
  if (nc > 0) {
    need(m_jobs[size_t(p.types)], nc);
    const size_t no = m_jobs[size_t(p.offsets)].source.values;
    if (no == nc + 1) {
      int64_t o0 = -1;
      select(p.offsets, &o0, 0, 1);
      round();
      if (o0 == 0) skip = 1;
    }
    if (no - skip != nc) m_fail("offsets has " + std::to_string(no - skip) + " entries, expected " + std::to_string(nc));
  }
  for (auto [e, i] : p.pointData) need(m_jobs[size_t(e)], np * size_t(g.pointData[i].components));
  for (auto [e, i] : p.cellData) need(m_jobs[size_t(e)], nc * size_t(g.cellData[i].components));

  // The share's cells: their end offsets (and the end of the cell before),
  // types and cell data.
  const size_t c0 = nc * size_t(part) / size_t(parts), c1 = nc * size_t(part + 1) / size_t(parts), m = c1 - c0;
  out.firstCell = c0;
  std::vector<int64_t> ends(m + 1, 0);
  g.types.resize(m);
  for (auto [e, i] : p.cellData) g.cellData[i].values.resize(m * size_t(g.cellData[i].components));
  if (m) {
    const size_t before = c0 ? 1 : 0;
    select(p.offsets, ends.data() + 1 - before, skip + c0 - before, m + before);
    select(p.types, g.types.data(), c0, m);
    for (auto [e, i] : p.cellData) {
      const size_t k = size_t(g.cellData[i].components);
      select(e, g.cellData[i].values.data(), c0 * k, m * k);
    }
    round();
  }
  for (size_t c = 0; c < m; ++c)
    if (ends[c] < 0 || ends[c + 1] < ends[c])
      m_fail("cell " + std::to_string(c0 + c) + " has bad connectivity offsets");
  const int64_t lo = ends[0], hi = ends[m];
  if (m) {
    const size_t k = m_jobs[size_t(p.connectivity)].source.values;
    if (k < size_t(hi))
      m_fail("connectivity: has " + std::to_string(k) + " values, expected " + std::to_string(hi) + " (truncated?)");
  }
  g.offsets.resize(m + 1);
  for (size_t c = 0; c <= m; ++c) g.offsets[c] = ends[c] - lo;
  ends = {};
  g.connectivity.resize(size_t(hi - lo));
  if (hi > lo) {
    select(p.connectivity, g.connectivity.data(), size_t(lo), size_t(hi - lo));
    round();
  }
  for (size_t c = 0; c < m; ++c) {
    if (!cellTypeName(g.types[c]))
      m_fail("cell " + std::to_string(c0 + c) + " has unknown cell type " + std::to_string(int(g.types[c])));
    for (int64_t k = g.offsets[c]; k < g.offsets[c + 1]; ++k)
      if (g.connectivity[size_t(k)] < 0 || size_t(g.connectivity[size_t(k)]) >= np)
        m_fail("cell " + std::to_string(c0 + c) + " uses point index " + std::to_string(g.connectivity[size_t(k)]) +
               ", out of range [0, " + std::to_string(np) + ")");
  }

  // The points the share uses, in file order: a bitmap of the file's points
  // (one bit each, and a count per 64) instead of a sort, then each
  // connectivity entry renumbered by the points marked before it.
  {
    std::vector<uint64_t> used((np + 63) / 64, 0);
    for (int64_t v : g.connectivity) used[size_t(v) >> 6] |= uint64_t(1) << (v & 63);
    std::vector<uint32_t> before(used.size());
    size_t n = 0;
    for (size_t w = 0; w < used.size(); ++w) before[w] = uint32_t(n), n += size_t(std::popcount(used[w]));
    if (n > 0xfffffff0u) m_fail("more than 2^32 points in one rank's share are not supported");
    out.ids.reserve(n);
    for (size_t w = 0; w < used.size(); ++w)
      for (uint64_t bits = used[w]; bits; bits &= bits - 1) out.ids.push_back(w * 64 + uint64_t(std::countr_zero(bits)));
    for (int64_t& v : g.connectivity) {
      const size_t w = size_t(v) >> 6;
      v = int64_t(before[w]) + std::popcount(used[w] & ((uint64_t(1) << (v & 63)) - 1));
    }
  }
  const size_t nl = out.ids.size();
  g.points.resize(3 * nl);
  for (auto [e, i] : p.pointData) g.pointData[i].values.resize(nl * size_t(g.pointData[i].components));
  if (nl) {
    if (p.points >= 0) select(p.points, g.points.data(), 0, 3 * nl, &out.ids, 3);
    for (auto [e, i] : p.pointData) {
      const int k = g.pointData[i].components;
      select(e, g.pointData[i].values.data(), 0, nl * size_t(k), &out.ids, k);
    }
    round();
  }
  m_jobs.clear();
  decoded.clear();
  m_file.release();
  m_header = std::string();
  for (size_t i = 0; i < g.points.size(); ++i) {
    const double x = g.points[i];
    if (!std::isfinite(x) || std::fabs(x) > 3.4028234663852886e38) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", x);
      m_fail("point " + std::to_string(out.ids[i / 3]) + " has " +
             (std::isfinite(x) ? "a coordinate beyond float range (" : "a non-finite coordinate (") + buf + ")");
    }
  }
  g.validate();  // (the rest: counts of the arrays)
  return out;
}

}  // namespace

namespace mesh {
VtuLayout probeVtu(const std::string& path) { return VtuParser(path).probe(); }
VtuShare readVtuShare(const std::string& path, int part, int parts) { return VtuParser(path).parseShare(part, parts); }
}  // namespace mesh

UnstructuredGrid readVtu(const std::string& path) {
  UnstructuredGrid g = VtuParser(path).parse();
  g.validate();
  return g;
}

namespace mesh {
UnstructuredGrid readPolyDataGrid(const std::string& path) {
  UnstructuredGrid g = VtuParser(path, true).parse();
  g.validate();
  return g;
}
}  // namespace mesh

UnstructuredGrid readVtuPieces(const std::string& path, int first, int count, int* pieces) {
  UnstructuredGrid g = VtuParser(path).parse(first, count, pieces);
  g.validate();
  return g;
}

}  // namespace tetvr
