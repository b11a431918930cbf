// tetvr plot S.json [S2.json ...] --out DIR: charts of stats files (PNG and
// SVG), drawn by share/plot_stats.py with matplotlib.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "tetvr/types.hpp"

namespace tetvr::cli {

void addPlot(CLI::App& app) {
  auto* cmd = app.add_subcommand("plot", "Charts of stats files: per-rank breakdown, merge load, scaling, imbalance");
  auto files = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>("plots");
  cmd->add_option("stats", *files, "Stats JSON files (several: time against P)")->required();
  cmd->add_option("--out", *out, "Output folder")->capture_default_str();
  cmd->callback([files, out] {
    // The script sits in share/ beside the build folder, or in TETVR_SHARE.
    std::string share = getenv("TETVR_SHARE") ? getenv("TETVR_SHARE") : std::string(TETVR_SOURCE_DIR) + "/share";
    std::string script = share + "/plot_stats.py";
    if (!std::filesystem::exists(script)) throw InputError(script + ": plotting script not found (set TETVR_SHARE)");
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
