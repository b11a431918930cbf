// A whole file in memory (memory-mapped, or read into one buffer where it
// cannot be mapped) and a parser over it with error messages that name the
// file and the byte offset (used by the legacy VTK, .vtu and .off readers).
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "tetvr/types.hpp"

namespace tetvr::mesh {

// A file's bytes, mapped privately (copy on write: a parser may write into
// them, as pugixml's in-place parse does, without touching the file).
// release() gives the memory back before the object goes (a reader frees
// its input as soon as the arrays are decoded).
class MappedFile {
 public:
  MappedFile() = default;  // no file: empty
  explicit MappedFile(const std::string& path);
  ~MappedFile() { release(); }
  MappedFile(MappedFile&& o) noexcept { *this = std::move(o); }
  MappedFile& operator=(MappedFile&& o) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const std::string& path() const { return m_path; }
  char* data() { return m_data; }
  const char* data() const { return m_data; }
  size_t size() const { return m_size; }
  std::string_view view() const { return {m_data, m_size}; }
  void release();

 private:
  std::string m_path;
  char* m_data = nullptr;
  size_t m_size = 0;
  bool m_mapped = false;  // else m_data is new[]'d (or null for an empty file)
};

std::string readFileBytes(const std::string& path);

class ByteReader {
 public:
  ByteReader(std::string path, std::string data)
      : m_path(std::move(path)), m_owned(std::move(data)), m_data(m_owned) {}
  explicit ByteReader(MappedFile file) : m_path(file.path()), m_file(std::move(file)), m_data(m_file.view()) {}
  const std::string& path() const { return m_path; }
  size_t offset() const { return m_pos; }
  size_t remaining() const { return m_data.size() - m_pos; }
  bool atEnd() { skipSpace(); return m_pos >= m_data.size(); }

  [[noreturn]] void fail(const std::string& what) const;
  void skipSpace();
  // Next whitespace-separated token; empty at end of file.
  std::string_view token();
  std::string_view requireToken(const char* what);
  std::string_view line();  // rest of the current line, without the newline
  int64_t integer(const char* what);
  double real(const char* what);
  double realToken(std::string_view token, const char* what) const;  // a token real() would accept
  // After a header line in binary mode the data starts right after its newline.
  const char* take(size_t bytes, const char* what);
  void seek(size_t pos) { m_pos = pos; }
  bool atLineStart() const { return m_pos == 0 || m_data[m_pos - 1] == '\n'; }

 private:
  std::string m_path, m_owned;
  MappedFile m_file;
  std::string_view m_data;
  size_t m_pos = 0;
};

}  // namespace tetvr::mesh
