#include "mesh/byte_reader.hpp"

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "io/input_file.hpp"

namespace tetvr::mesh {

std::string readFileBytes(const std::string& path) { return io::readInputFile(path); }

void ByteReader::fail(const std::string& what) const {
  throw InputError(m_path + ": byte " + std::to_string(m_pos) + ": " + what);
}

void ByteReader::skipSpace() {
  while (m_pos < m_data.size() && std::isspace(static_cast<unsigned char>(m_data[m_pos]))) ++m_pos;
}

std::string_view ByteReader::token() {
  skipSpace();
  size_t b = m_pos;
  while (m_pos < m_data.size() && !std::isspace(static_cast<unsigned char>(m_data[m_pos]))) ++m_pos;
  return std::string_view(m_data).substr(b, m_pos - b);
}

std::string_view ByteReader::requireToken(const char* what) {
  auto t = token();
  if (t.empty()) fail(std::string("unexpected end of file, expected ") + what);
  return t;
}

std::string_view ByteReader::line() {
  size_t b = m_pos;
  while (m_pos < m_data.size() && m_data[m_pos] != '\n') ++m_pos;
  size_t e = m_pos;
  if (m_pos < m_data.size()) ++m_pos;
  if (e > b && m_data[e - 1] == '\r') --e;
  return std::string_view(m_data).substr(b, e - b);
}

int64_t ByteReader::integer(const char* what) {
  auto t = requireToken(what);
  int64_t v = 0;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || p != t.data() + t.size())
    fail(std::string("expected an integer (") + what + "), found '" + std::string(t.substr(0, 40)) + "'");
  return v;
}

double ByteReader::real(const char* what) {
  auto t = requireToken(what);
  double v = 0;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc::result_out_of_range) {
    // from_chars rejects denormals and huge values; strtod accepts them.
    std::string s(t);
    v = std::strtod(s.c_str(), nullptr);
  } else if (ec != std::errc() || p != t.data() + t.size()) {
    std::string s(t);
    char* end = nullptr;
    v = std::strtod(s.c_str(), &end);  // accepts "nan", "inf"
    if (end != s.c_str() + s.size())
      fail(std::string("expected a number (") + what + "), found '" + s.substr(0, 40) + "'");
  }
  return v;
}

const char* ByteReader::take(size_t bytes, const char* what) {
  if (bytes > remaining())
    fail(std::string("file truncated: ") + what + " needs " + std::to_string(bytes) +
         " bytes, only " + std::to_string(remaining()) + " left");
  const char* p = m_data.data() + m_pos;
  m_pos += bytes;
  return p;
}

}  // namespace tetvr::mesh
