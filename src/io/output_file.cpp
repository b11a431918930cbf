#include "io/output_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "tetvr/types.hpp"

namespace tetvr::io {

void writeAtomically(const std::string& path, const std::function<void(const std::string& target)>& write) {
  if (path.empty()) throw IoError("empty output path");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw IoError(path + ": is a directory, not a file to write");
    if (!S_ISREG(st.st_mode)) {  // a device or a FIFO: no temporary file
      write(path);
      return;
    }
  }
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot write (" + std::strerror(e) + ")");
  }
}

}  // namespace tetvr::io
