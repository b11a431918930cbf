// tetvr plot S.json [S2.json ...] --out DIR: charts of stats files (PNG and
// SVG), drawn by plot_stats.py with matplotlib: the source tree's share/
// when this executable is the build folder's, else the install prefix's
// share/tetvr, found from the executable's own folder (the prefix may move),
// or the folder TETVR_SHARE names.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "tetvr/types.hpp"

namespace tetvr::cli {
namespace {
std::string shareDir() {
  if (const char* env = getenv("TETVR_SHARE"); env && *env) return env;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path bin = fs::read_symlink("/proc/self/exe", ec).parent_path();
  if (ec) return std::string(TETVR_SOURCE_DIR) + "/share";
  if (fs::equivalent(bin, fs::path(TETVR_BUILD_DIR), ec)) return std::string(TETVR_SOURCE_DIR) + "/share";
  return (bin / TETVR_SHARE_FROM_BIN).lexically_normal().string();
}
}  // namespace

void addPlot(CLI::App& app) {
  auto* cmd = app.add_subcommand("plot", "Charts of stats files: per-rank breakdown, merge load, scaling, imbalance");
  auto files = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>("plots");
  cmd->add_option("stats", *files, "Stats JSON files (several: time against P)")->required();
  cmd->add_option("--out", *out, "Output folder")->capture_default_str();
  cmd->callback([files, out] {
    std::string script = shareDir() + "/plot_stats.py";
    if (!std::filesystem::exists(script))
      throw InputError(script + ": plotting script not found (set TETVR_SHARE to the folder that has it)");
    // Debian's python3-matplotlib (installed by scripts/install-deps.sh).
    std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    std::vector<std::string> args = {python, script, "--out", *out};
    for (auto& f : *files) args.push_back(f);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::cout.flush();
    execvp(argv[0], argv.data());
    throw InputError("cannot run " + python + " (" + std::strerror(errno) + ")");
  });
}

}  // namespace tetvr::cli
