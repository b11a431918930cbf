// PLOT3D binary files as bytes: byte order, Fortran records (with
// gfortran's sub-records) and the layout of a grid (XYZ) or solution (Q)
// file, detected as VTK's vtkMultiBlockPLOT3DReader auto-detection does.
// Every read is bounds-checked against the file, every failure names the
// file and the byte offset.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tetvr::mesh::plot3d {

// The whole file and how to read its numbers.
class File {
 public:
  File(std::string path, std::string bytes) : m_path(std::move(path)), m_data(std::move(bytes)) {}
  const std::string& path() const { return m_path; }
  size_t size() const { return m_data.size(); }
  bool bigEndian = true;
  bool markers = false;  // Fortran unformatted: each record between two byte counts

  bool has(uint64_t offset, uint64_t bytes) const { return offset <= size() && bytes <= size() - offset; }
  [[noreturn]] void fail(uint64_t offset, const std::string& what) const;
  int32_t int32(uint64_t offset) const;        // checked
  uint32_t word(uint64_t offset) const;        // unchecked: has(offset, 4) holds
  char byteAt(uint64_t offset) const { return m_data[offset]; }  // unchecked
  // Looks like ASCII PLOT3D (VTK's test: the first 12 bytes are digits, '.' or white space).
  bool looksAscii() const;

 private:
  std::string m_path, m_data;
};

// A run of bytes of a logical record: one part without markers or in an
// ordinary Fortran record, several where gfortran split a long record.
struct Part {
  uint64_t offset, bytes;
};
struct Record {
  std::vector<Part> parts;
  uint64_t begin = 0, end = 0;  // file offsets: the first marker, past the last one
  uint64_t bytes() const;
};

// The record at `offset` (with markers: checks each sub-record's closing
// marker; without: `bytes` bytes, which must be in the file). `what` names
// it in messages.
Record readRecord(const File& f, uint64_t offset, uint64_t bytes, const std::string& what);

// Reads a record's values in sequence (across sub-record boundaries).
class Cursor {
 public:
  Cursor(const File& f, const Record& r) : m_file(f), m_record(r) {}
  uint64_t offset() const;             // file offset of the next value
  double real(bool doublePrecision);   // one float or double
  int32_t integer();
  void skip(uint64_t bytes);

 private:
  void take(unsigned char* out, unsigned n);
  const File& m_file;
  const Record& m_record;
  size_t m_part = 0;
  uint64_t m_at = 0;  // within the part
};

// What a grid file holds and where its grids' records begin.
struct GridLayout {
  bool multiGrid = false, doublePrecision = false, iblank = false;
  int dimensions = 3;
  std::vector<std::array<int64_t, 3>> dims;  // per grid (the third is 1 in 2D)
  uint64_t dataOffset = 0;                    // the first grid's record
  uint64_t points(size_t grid) const { return uint64_t(dims[grid][0]) * uint64_t(dims[grid][1]) * uint64_t(dims[grid][2]); }
};

// Detects byte order, record markers, grid count, 2D or 3D, precision and
// IBLANK of a grid file (sets f.bigEndian and f.markers).
GridLayout detectGridLayout(File& f);

// A solution file's layout, given its grid file's: byte order and markers
// are detected in the Q file itself, its dimensions must match the grids'.
// Returns the offset of the first grid's header (fsmach, alpha, re, time).
uint64_t detectQLayout(File& q, const GridLayout& grid);

}  // namespace tetvr::mesh::plot3d
