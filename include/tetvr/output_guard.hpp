// The check every command that writes makes before it writes: an output must
// not be one of the run's inputs (or their pieces and steps), by any route to
// the same file: another spelling of the path, a symlink (realpath) or a hard
// link (the same device and inode), and two outputs of one run must not
// name the same file. A refusal is an InputError (exit 2) naming the flag,
// the output and the input.
#pragma once
#include <string>
#include <sys/types.h>
#include <vector>

namespace tetvr {

class OutputGuard {
 public:
  // `inputs`: every file the run reads (inputFilesOf, tetvr/mesh_share.hpp, expands indexes).
  explicit OutputGuard(const std::vector<std::string>& inputs);
  // Throws if `path` is, or resolves to, an input, or names the same file as
  // an output remembered before. `remember`: keep it for the next checks
  // (the outputs named up front); a run's numbered frames are checked one by
  // one as they are written, not kept (memory bounded over many frames).
  void check(const std::string& flag, const std::string& path, bool remember = true);

 private:
  struct File {
    std::string path, canonical;
    bool exists = false;
    dev_t dev = 0;
    ino_t ino = 0;
  };
  static File identify(const std::string& path);
  static bool same(const File& a, const File& b);
  std::vector<File> m_inputs;
  std::vector<std::pair<std::string, File>> m_outputs;
};

}  // namespace tetvr
