// Reads a whole file into memory and parses it with error messages that name
// the file and the byte offset (used by the legacy VTK and .off readers).
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "tetvr/types.hpp"

namespace tetvr::mesh {

std::string readFileBytes(const std::string& path);

class ByteReader {
 public:
  ByteReader(std::string path, std::string data) : m_path(std::move(path)), m_data(std::move(data)) {}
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
  // After a header line in binary mode the data starts right after its newline.
  const char* take(size_t bytes, const char* what);
  void seek(size_t pos) { m_pos = pos; }
  bool atLineStart() const { return m_pos == 0 || m_data[m_pos - 1] == '\n'; }

 private:
  std::string m_path, m_data;
  size_t m_pos = 0;
};

}  // namespace tetvr::mesh
