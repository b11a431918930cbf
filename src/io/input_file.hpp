// The one door every reader opens its files through (.vtk, .vtu, .pvtu
// indexes and pieces, .pvd collections, .off, transfer-function and camera
// JSON, .npy): only a regular file is read. A FIFO, a device, a socket or a
// folder is refused with an InputError naming the file, before any read:
// open() uses O_NONBLOCK (a FIFO with no writer would otherwise block it
// forever) and fstat() of the open descriptor decides (no race with a stat
// of the name). A read takes at most the size fstat() gave, so a file that
// grows or lies about its size (/dev/zero behind a name) cannot be read until
// an allocation fails.
#pragma once
#include <cstdint>
#include <string>

namespace tetvr::io {

// A regular file, open for reading; closes itself.
class InputFile {
 public:
  // Throws InputError (missing, not a regular file) or IoError (no
  // permission, a read error) naming `path`; `kind` says what the file is
  // for in the message ("mesh file", "piece", "transfer function").
  explicit InputFile(const std::string& path, const char* kind = "input file");
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  uint64_t size() const { return m_size; }
  // The open descriptor of the regular file (to mmap it; still owned here).
  int descriptor() const { return m_fd; }
  const std::string& path() const { return m_path; }
  // The whole file (at most size() bytes: a file that grew meanwhile is
  // read up to the size it had when opened).
  std::string readAll();
  // `bytes` at `offset`; throws InputError if the file holds fewer.
  void readAt(uint64_t offset, void* out, size_t bytes);

 private:
  std::string m_path;
  int m_fd = -1;
  uint64_t m_size = 0;
};

// The whole of a regular file (InputFile(path, kind).readAll()).
std::string readInputFile(const std::string& path, const char* kind = "input file");
// Throws as InputFile does unless `path` is a regular file; returns its size.
uint64_t checkInputFile(const std::string& path, const char* kind = "input file");

}  // namespace tetvr::io
