#include "io/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "tetvr/types.hpp"

namespace tetvr::io {
namespace {

const char* typeName(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

}  // namespace

InputFile::InputFile(const std::string& path, const char* kind) : m_path(path) {
  if (path.empty()) throw InputError(std::string("empty path for the ") + kind);
  m_fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (m_fd < 0) {
    const int e = errno;
    const std::string why = path + ": cannot open " + kind + " (" + std::strerror(e) + ")";
    if (e == EACCES || e == EIO || e == EMFILE || e == ENFILE || e == ENOMEM) throw IoError(why);
    throw InputError(why);
  }
  struct stat st {};
  if (::fstat(m_fd, &st) != 0) {
    const int e = errno;
    ::close(m_fd);
    throw IoError(path + ": cannot stat " + kind + " (" + std::strerror(e) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(m_fd);
    throw InputError(path + ": is " + typeName(st.st_mode) + ", not a regular file (" + kind + " expected): not read");
  }
  // Back to blocking reads (a regular file never blocks; O_NONBLOCK only kept open() from waiting).
  const int flags = ::fcntl(m_fd, F_GETFL);
  if (flags >= 0) ::fcntl(m_fd, F_SETFL, flags & ~O_NONBLOCK);
  m_size = uint64_t(st.st_size);
}

InputFile::~InputFile() {
  if (m_fd >= 0) ::close(m_fd);
}

void InputFile::readAt(uint64_t offset, void* out, size_t bytes) {
  auto* p = static_cast<char*>(out);
  size_t done = 0;
  while (done < bytes) {
    const ssize_t n = ::pread(m_fd, p + done, bytes - done, off_t(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw IoError(m_path + ": read error (" + std::strerror(errno) + ")");
    if (n == 0)
      throw InputError(m_path + ": file truncated: needs " + std::to_string(offset + bytes) + " bytes, holds " +
                       std::to_string(offset + done));
    done += size_t(n);
  }
}

std::string InputFile::readAll() {
  std::string data(size_t(m_size), '\0');
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::pread(m_fd, data.data() + done, data.size() - done, off_t(done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw IoError(m_path + ": read error (" + std::strerror(errno) + ")");
    if (n == 0) break;  // shrank meanwhile: what is there
    done += size_t(n);
  }
  data.resize(done);
  return data;
}

std::string readInputFile(const std::string& path, const char* kind) { return InputFile(path, kind).readAll(); }

uint64_t checkInputFile(const std::string& path, const char* kind) { return InputFile(path, kind).size(); }

}  // namespace tetvr::io
