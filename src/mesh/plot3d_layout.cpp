// PLOT3D layout detection. The rules are VTK's (vtkMultiBlockPLOT3DReader's
// auto-detection): a Fortran file is recognised by its first record marker
// being repeated after the record; a multi-grid file by a first record of
// one int; 2D or 3D by the size of the dimensions record; precision and
// IBLANK by the size of the first grid's record. A C (stream) file has no
// markers and is recognised by its size matching one layout exactly. The
// byte order is VTK's guess (a first int below 2^24 has a zero first byte
// when big-endian) and, where the guess reads no layout, the other order.
#include "mesh/plot3d_layout.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

#include "tetvr/types.hpp"

namespace tetvr::mesh::plot3d {

namespace {

constexpr uint64_t kAny = std::numeric_limits<uint64_t>::max();

// a * b, or kAny where it would pass `limit` (the file size bounds every count).
uint64_t mulCapped(uint64_t a, uint64_t b, uint64_t limit) {
  if (a != 0 && b > limit / a) return kAny;
  return a * b;
}

std::string dimsText(const std::array<int64_t, 3>& d, int nd) {
  std::string s = std::to_string(d[0]) + "x" + std::to_string(d[1]);
  if (nd == 3) s += "x" + std::to_string(d[2]);
  return s;
}

// Bytes of one grid's record payload.
uint64_t gridBytes(uint64_t points, int nd, int precision, bool iblank, uint64_t limit) {
  return mulCapped(points, uint64_t(nd * precision + (iblank ? 4 : 0)), limit);
}

bool guessBigEndian(const File& f) {
  const uint32_t w = f.word(0);  // as stored, byte 0 first
  unsigned char b[4];
  std::memcpy(b, &w, 4);
  return b[0] == 0 && b[3] != 0;
}

// Whether the first int is a record marker repeated after its record.
bool hasMarkers(const File& f) {
  const int32_t m = f.int32(0);
  return m > 0 && f.has(4 + uint64_t(m), 4) && f.int32(4 + uint64_t(m)) == m;
}

// The grid count and dimensions from the header records of a Fortran file.
// Once the markers are recognised the byte order is certain, so a header
// that does not parse is an error, not a reason to try the other order.
GridLayout fortranGrid(const File& f) {
  GridLayout L;
  const uint64_t limit = f.size();
  Record first = readRecord(f, 0, kAny, "the first record");
  uint64_t n = 1, off = 0;
  if (first.bytes() == 4) {
    L.multiGrid = true;
    const int32_t count = f.int32(first.parts[0].offset);
    if (count < 1) f.fail(first.parts[0].offset, "grid count " + std::to_string(count) + ": expected at least 1");
    n = uint64_t(count);
    off = first.end;
  }
  Record dimsRec = off == 0 ? first : readRecord(f, off, kAny, "the grid dimensions record");
  if (dimsRec.bytes() == 12 * n) L.dimensions = 3;
  else if (dimsRec.bytes() == 8 * n) L.dimensions = 2;
  else
    f.fail(dimsRec.begin, "the grid dimensions record has " + std::to_string(dimsRec.bytes()) + " bytes: expected " +
                              std::to_string(12 * n) + " (" + std::to_string(n) + " 3D grid" + (n > 1 ? "s" : "") +
                              ") or " + std::to_string(8 * n) + " (2D)");
  Cursor c(f, dimsRec);
  for (uint64_t g = 0; g < n; ++g) {
    std::array<int64_t, 3> d{1, 1, 1};
    for (int a = 0; a < L.dimensions; ++a) {
      const uint64_t at = c.offset();
      d[size_t(a)] = c.integer();
      if (d[size_t(a)] < 1)
        f.fail(at, "grid " + std::to_string(g + 1) + " has dimension " + std::to_string(d[size_t(a)]) + ": expected at least 1");
    }
    uint64_t pts = 1;
    for (int a = 0; a < 3; ++a) pts = mulCapped(pts, uint64_t(d[size_t(a)]), limit);
    if (pts == kAny || gridBytes(pts, L.dimensions, 4, false, limit) == kAny)
      f.fail(dimsRec.begin, "grid " + std::to_string(g + 1) + " of " + dimsText(d, L.dimensions) +
                                " points cannot fit in the file's " + std::to_string(limit) + " bytes");
    L.dims.push_back(d);
  }
  L.dataOffset = dimsRec.end;
  // Precision and IBLANK from the first grid's record, as VTK does.
  const uint64_t pts = L.points(0);
  Record r = readRecord(f, L.dataOffset, kAny, "grid 1's coordinates record");
  for (int prec : {4, 8})
    for (bool ib : {false, true})
      if (r.bytes() == gridBytes(pts, L.dimensions, prec, ib, limit)) {
        L.doublePrecision = prec == 8, L.iblank = ib;
        return L;
      }
  const int nd = L.dimensions;
  f.fail(r.begin, "grid 1's coordinates record has " + std::to_string(r.bytes()) + " bytes: for " +
                      dimsText(L.dims[0], nd) + " points expected " + std::to_string(gridBytes(pts, nd, 4, false, kAny)) +
                      " (single precision), " + std::to_string(gridBytes(pts, nd, 4, true, kAny)) + " (single, IBLANK), " +
                      std::to_string(gridBytes(pts, nd, 8, false, kAny)) + " (double) or " +
                      std::to_string(gridBytes(pts, nd, 8, true, kAny)) + " (double, IBLANK)");
}

// A C (stream) file: the layout whose size is the file's, in VTK's order
// (single grid before multi-grid; single before double precision; without
// IBLANK before with; 2D before 3D).
bool streamGrid(const File& f, GridLayout& L) {
  const uint64_t size = f.size(), limit = f.size();
  for (bool multi : {false, true})
    for (int prec : {4, 8})
      for (bool ib : {false, true})
        for (int nd : {2, 3}) {
          uint64_t n = 1, at = 0;
          if (multi) {
            const int32_t count = f.int32(0);
            if (count < 1 || uint64_t(count) > (size - 4) / uint64_t(4 * nd)) continue;
            n = uint64_t(count), at = 4;
          }
          uint64_t total = at + 4 * uint64_t(nd) * n;
          bool ok = true;
          for (uint64_t g = 0; g < n && ok; ++g) {
            uint64_t pts = 1;
            for (int a = 0; a < nd; ++a) {
              const int32_t d = f.int32(at + 4 * (g * uint64_t(nd) + uint64_t(a)));
              if (d < 1) { ok = false; break; }
              pts = mulCapped(pts, uint64_t(d), limit);
            }
            const uint64_t b = ok ? gridBytes(pts, nd, prec, ib, limit) : kAny;
            if (b == kAny || b > size - total) ok = false;
            else total += b;
          }
          if (!ok || total != size) continue;
          L = GridLayout{};
          L.multiGrid = multi, L.doublePrecision = prec == 8, L.iblank = ib, L.dimensions = nd;
          for (uint64_t g = 0; g < n; ++g) {
            std::array<int64_t, 3> d{1, 1, 1};
            for (int a = 0; a < nd; ++a) d[size_t(a)] = f.int32(at + 4 * (g * uint64_t(nd) + uint64_t(a)));
            L.dims.push_back(d);
          }
          L.dataOffset = at + 4 * uint64_t(nd) * n;
          return true;
        }
  return false;
}

// Why no stream layout fits, as the header reads in the current byte order.
std::string streamMismatch(const File& f) {
  std::array<int64_t, 3> d{f.int32(0), f.int32(4), f.int32(8)};
  std::string s = "no PLOT3D layout (single or multi-grid, 2D or 3D, single or double precision, with or without IBLANK, "
                  "with or without Fortran record markers) matches its " + std::to_string(f.size()) + " bytes";
  if (d[0] >= 1 && d[1] >= 1 && d[2] >= 1 && d[0] < (1 << 24) && d[1] < (1 << 24) && d[2] < (1 << 24)) {
    const uint64_t pts = uint64_t(d[0]) * uint64_t(d[1]) * uint64_t(d[2]);
    s += std::string("; as one 3D ") + (f.bigEndian ? "big" : "little") + "-endian grid of " + dimsText(d, 3) +
         " points without record markers it would have " + std::to_string(12 + gridBytes(pts, 3, 4, false, kAny)) +
         " bytes (single precision), " + std::to_string(12 + gridBytes(pts, 3, 4, true, kAny)) + " (with IBLANK), " +
         std::to_string(12 + gridBytes(pts, 3, 8, false, kAny)) + " (double) or " +
         std::to_string(12 + gridBytes(pts, 3, 8, true, kAny)) + " (double, IBLANK)";
  } else {
    s += "; its first ints (" + std::to_string(d[0]) + ", " + std::to_string(d[1]) + ", " + std::to_string(d[2]) +
         ") are no grid dimensions in either byte order";
  }
  return s;
}

}  // namespace

void File::fail(uint64_t offset, const std::string& what) const {
  throw InputError(m_path + ": byte " + std::to_string(offset) + ": " + what);
}

uint32_t File::word(uint64_t offset) const {
  uint32_t w;
  std::memcpy(&w, m_data.data() + offset, 4);
  return w;
}

int32_t File::int32(uint64_t offset) const {
  if (!has(offset, 4)) fail(offset, "file truncated: expected a 4-byte integer, " + std::to_string(size() - std::min<uint64_t>(offset, size())) + " bytes left");
  uint32_t w = word(offset);
  const bool hostBig = std::endian::native == std::endian::big;
  if (bigEndian != hostBig) w = __builtin_bswap32(w);
  int32_t v;
  std::memcpy(&v, &w, 4);
  return v;
}

bool File::looksAscii() const {
  if (size() < 12) return false;
  for (size_t i = 0; i < 12; ++i) {
    const char c = m_data[i];
    if (!((c >= '0' && c <= '9') || c == '.' || c == ' ' || c == '\r' || c == '\n' || c == '\t')) return false;
  }
  return true;
}

uint64_t Record::bytes() const {
  uint64_t b = 0;
  for (auto& p : parts) b += p.bytes;
  return b;
}

Record readRecord(const File& f, uint64_t offset, uint64_t bytes, const std::string& what) {
  Record r;
  r.begin = offset;
  if (!f.markers) {
    if (!f.has(offset, bytes))
      f.fail(offset, "file truncated: " + what + " needs " + std::to_string(bytes) + " bytes, " +
                         std::to_string(f.size() - std::min<uint64_t>(offset, f.size())) + " left");
    r.parts.push_back({offset, bytes});
    r.end = offset + bytes;
    return r;
  }
  // gfortran splits records over 2 GiB into sub-records: a negative leading
  // marker says another sub-record follows.
  uint64_t at = offset;
  bool more = true;
  while (more) {
    if (!f.has(at, 4)) f.fail(at, "file truncated: " + what + ": expected a Fortran record marker");
    const int32_t lead = f.int32(at);
    more = lead < 0;
    const uint64_t len = lead < 0 ? uint64_t(-int64_t(lead)) : uint64_t(lead);
    if (!f.has(at + 4, len) || !f.has(at + 4 + len, 4))
      f.fail(at, "file truncated: " + what + ": its record marker says " + std::to_string(len) + " bytes, " +
                     std::to_string(f.size() - at - 4) + " follow it");
    const int32_t trail = f.int32(at + 4 + len);
    if (uint64_t(trail < 0 ? -int64_t(trail) : int64_t(trail)) != len)
      f.fail(at + 4 + len, what + ": the record markers disagree (" + std::to_string(lead) + " before, " +
                               std::to_string(trail) + " after)");
    r.parts.push_back({at + 4, len});
    at += 8 + len;
  }
  r.end = at;
  if (bytes != kAny && r.bytes() != bytes)
    f.fail(offset, what + ": the record has " + std::to_string(r.bytes()) + " bytes, expected " + std::to_string(bytes));
  return r;
}

uint64_t Cursor::offset() const {
  if (m_part >= m_record.parts.size()) return m_record.end;
  return m_record.parts[m_part].offset + m_at;
}

void Cursor::take(unsigned char* out, unsigned n) {
  for (unsigned k = 0; k < n;) {
    while (m_part < m_record.parts.size() && m_at == m_record.parts[m_part].bytes) ++m_part, m_at = 0;
    if (m_part >= m_record.parts.size()) m_file.fail(m_record.end, "record ends inside a value");
    const Part& p = m_record.parts[m_part];
    const unsigned c = unsigned(std::min<uint64_t>(n - k, p.bytes - m_at));
    for (unsigned b = 0; b < c; ++b) out[k + b] = (unsigned char)(m_file.byteAt(p.offset + m_at + b));
    m_at += c, k += c;
  }
  const bool hostBig = std::endian::native == std::endian::big;
  if (m_file.bigEndian != hostBig)
    for (unsigned a = 0, b = n - 1; a < b; ++a, --b) std::swap(out[a], out[b]);
}

double Cursor::real(bool doublePrecision) {
  unsigned char b[8];
  if (doublePrecision) {
    take(b, 8);
    double v;
    std::memcpy(&v, b, 8);
    return v;
  }
  take(b, 4);
  float v;
  std::memcpy(&v, b, 4);
  return double(v);
}

int32_t Cursor::integer() {
  unsigned char b[4];
  take(b, 4);
  int32_t v;
  std::memcpy(&v, b, 4);
  return v;
}

void Cursor::skip(uint64_t bytes) {
  while (bytes > 0) {
    while (m_part < m_record.parts.size() && m_at == m_record.parts[m_part].bytes) ++m_part, m_at = 0;
    if (m_part >= m_record.parts.size()) m_file.fail(m_record.end, "record ends early");
    const uint64_t c = std::min(bytes, m_record.parts[m_part].bytes - m_at);
    m_at += c, bytes -= c;
  }
}

GridLayout detectGridLayout(File& f) {
  if (f.size() < 12)
    f.fail(f.size(), "file truncated: " + std::to_string(f.size()) +
                         " bytes, too short for a PLOT3D grid file (dimensions and coordinates)");
  if (f.looksAscii())
    f.fail(0, "looks like an ASCII PLOT3D file (its first 12 bytes are digits and spaces): tetvr reads binary PLOT3D only");
  const bool guess = guessBigEndian(f);
  std::string why;
  for (bool big : {guess, !guess}) {
    f.bigEndian = big;
    f.markers = hasMarkers(f);
    if (f.markers) return fortranGrid(f);
    GridLayout L;
    if (streamGrid(f, L)) return L;
    if (big == guess) why = streamMismatch(f);
  }
  f.bigEndian = guess, f.markers = false;
  f.fail(f.size(), "not a binary PLOT3D grid file: " + why);
}

uint64_t detectQLayout(File& q, const GridLayout& grid) {
  if (q.size() < 4) q.fail(q.size(), "file truncated: " + std::to_string(q.size()) + " bytes, too short for a PLOT3D solution file");
  if (q.looksAscii())
    q.fail(0, "looks like an ASCII PLOT3D file (its first 12 bytes are digits and spaces): tetvr reads binary PLOT3D only");
  const uint64_t n = grid.dims.size();
  const int nd = grid.dimensions;
  const bool guess = guessBigEndian(q);
  std::string why;
  for (bool big : {guess, !guess}) {
    q.bigEndian = big;
    q.markers = hasMarkers(q);
    std::string reason;
    uint64_t off = 0;
    if (grid.multiGrid) {
      if (q.markers && q.int32(0) != 4) {
        reason = "its first record has " + std::to_string(q.int32(0)) + " bytes, not a grid count (the grid file is multi-grid)";
      } else {
        Record r = readRecord(q, 0, 4, "the grid count");
        const int32_t count = q.int32(r.parts[0].offset);
        if (uint64_t(count) != n || count < 1)
          reason = "it has " + std::to_string(count) + " grids, the grid file " + std::to_string(n);
        off = r.end;
      }
    }
    if (reason.empty()) {
      if (q.markers) {
        const Record r = readRecord(q, off, kAny, "the grid dimensions record");
        if (r.bytes() == (n * uint64_t(nd) + 2) * 4)
          q.fail(off, "an OVERFLOW-format Q file (nq and nqc after the dimensions): not supported; tetvr reads standard "
                      "PLOT3D Q files (density, momentum, stagnation energy)");
        if (r.bytes() != n * uint64_t(nd) * 4)
          reason = "its dimensions record has " + std::to_string(r.bytes()) + " bytes, expected " +
                   std::to_string(n * uint64_t(nd) * 4) + " for " + std::to_string(n) + " " + std::to_string(nd) + "D grid(s)";
      } else if (!q.has(off, n * uint64_t(nd) * 4)) {
        reason = "file truncated in the grid dimensions";
      }
    }
    if (reason.empty()) {
      const Record r = readRecord(q, off, n * uint64_t(nd) * 4, "the grid dimensions record");
      Cursor c(q, r);
      for (uint64_t g = 0; g < n && reason.empty(); ++g) {
        std::array<int64_t, 3> d{1, 1, 1};
        for (int a = 0; a < nd; ++a) d[size_t(a)] = c.integer();
        if (d != grid.dims[g])
          reason = "grid " + std::to_string(g + 1) + " is " + dimsText(d, nd) + " points, in the grid file " +
                   dimsText(grid.dims[g], nd);
      }
      if (reason.empty()) return r.end;
    }
    if (big == guess) why = reason;
  }
  q.bigEndian = guess;
  q.fail(0, "does not match the grid file: " + why);
}

}  // namespace tetvr::mesh::plot3d
