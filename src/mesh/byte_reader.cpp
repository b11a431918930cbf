#include "mesh/byte_reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <memory>

#include "io/input_file.hpp"

namespace tetvr::mesh {

MappedFile::MappedFile(const std::string& path) : m_path(path) {
  // The one input guard (src/io/input_file.hpp): a regular file only, opened
  // without blocking; then mapped (copy on write) at the size it had.
  io::InputFile in(path, "mesh file");
  if (in.size() > 0) {
    void* p = ::mmap(nullptr, size_t(in.size()), PROT_READ | PROT_WRITE, MAP_PRIVATE, in.descriptor(), 0);
    if (p != MAP_FAILED) {
      // The readers decode the bulk on several threads: read ahead of them.
      ::madvise(p, size_t(in.size()), MADV_WILLNEED);
      m_data = static_cast<char*>(p);
      m_size = size_t(in.size());
      m_mapped = true;
      return;
    }
  }
  // Not mappable: read it whole.
  const std::string bytes = in.readAll();
  if (!bytes.empty()) {
    m_data = new char[bytes.size()];
    std::memcpy(m_data, bytes.data(), bytes.size());
    m_size = bytes.size();
  }
}

MappedFile& MappedFile::operator=(MappedFile&& o) noexcept {
  if (this != &o) {
    release();
    m_path = std::move(o.m_path);
    m_data = o.m_data;
    m_size = o.m_size;
    m_mapped = o.m_mapped;
    o.m_data = nullptr;
    o.m_size = 0;
    o.m_mapped = false;
  }
  return *this;
}

void MappedFile::release() {
  if (m_mapped) ::munmap(m_data, m_size);
  else delete[] m_data;
  m_data = nullptr;
  m_size = 0;
  m_mapped = false;
}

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
  return m_data.substr(b, m_pos - b);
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
  return m_data.substr(b, e - b);
}

int64_t ByteReader::integer(const char* what) {
  auto t = requireToken(what);
  int64_t v = 0;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || p != t.data() + t.size())
    fail(std::string("expected an integer (") + what + "), found '" + std::string(t.substr(0, 40)) + "'");
  return v;
}

double ByteReader::real(const char* what) { return realToken(requireToken(what), what); }

double ByteReader::realToken(std::string_view t, const char* what) const {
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
