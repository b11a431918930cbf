#include "tetvr/output_guard.hpp"

#include <sys/stat.h>

#include <filesystem>

#include "tetvr/types.hpp"

namespace tetvr {

OutputGuard::File OutputGuard::identify(const std::string& path) {
  namespace fs = std::filesystem;
  File f;
  f.path = path;
  std::error_code ec;
  // Symlinks resolved where they exist; the rest of the path made absolute.
  fs::path c = fs::weakly_canonical(fs::path(path), ec);
  f.canonical = ec ? fs::absolute(fs::path(path), ec).lexically_normal().string() : c.string();
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) f.exists = true, f.dev = st.st_dev, f.ino = st.st_ino;
  return f;
}

bool OutputGuard::same(const File& a, const File& b) {
  if (a.exists && b.exists) return a.dev == b.dev && a.ino == b.ino;
  return a.canonical == b.canonical;
}

OutputGuard::OutputGuard(const std::vector<std::string>& inputs) {
  for (const std::string& p : inputs)
    if (!p.empty()) m_inputs.push_back(identify(p));
}

void OutputGuard::check(const std::string& flag, const std::string& path, bool remember) {
  if (path.empty()) return;
  const File out = identify(path);
  for (const File& in : m_inputs)
    if (same(out, in))
      throw InputError(flag + " '" + path + "' is an input of this run" +
                       (in.path == path ? std::string() : " (the same file as '" + in.path + "')") +
                       ": refusing to overwrite it");
  for (const auto& [other, f] : m_outputs)
    if (same(out, f)) {
      if (other == flag && !remember) continue;
      throw InputError(flag + " '" + path + "' and " + other + " '" + f.path + "' name the same file");
    }
  if (remember) m_outputs.push_back({flag, out});
}

}  // namespace tetvr
