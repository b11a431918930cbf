// tetvr view MESH [options]: the interactive viewer in the browser. The
// server is the Python package's (tetvr.viewer, on aiohttp); this command
// replaces itself with that Python before MPI starts, so that under
// `mpiexec -n P tetvr view ...` every rank is a Python process on mpi4py
// (rank 0 serves, every rank renders).
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"

namespace tetvr::cli {

namespace {
// Run by the Python: a clear message where the package is missing.
constexpr const char* kLauncher =
    "import sys\n"
    "try:\n"
    "    import tetvr.viewer as v\n"
    "except ImportError as e:\n"
    "    print('tetvr view: error: the tetvr Python package (with aiohttp and Pillow) is not importable by ' +\n"
    "          sys.executable + ' (' + str(e) + '): pip install \".[view]\" from the tetvr source, or set TETVR_PYTHON',\n"
    "          file=sys.stderr)\n"
    "    sys.exit(2)\n"
    "sys.exit(v.main(sys.argv[1:]))\n";
}  // namespace

int execViewer(int argc, char** argv) {
  const char* env = std::getenv("TETVR_PYTHON");
  std::string python = env && *env ? env : "python3";
  std::vector<std::string> args = {python, "-c", kLauncher};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  std::vector<char*> cargv;
  for (auto& a : args) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  std::cout.flush();
  execvp(cargv[0], cargv.data());
  std::cerr << "tetvr: error: cannot run " << python << " for the viewer (" << std::strerror(errno)
            << "); set TETVR_PYTHON to a Python with the tetvr package\n";
  return 2;
}

void addView(CLI::App& app) {
  // Listed for --help; main() hands `view` to execViewer before parsing.
  auto* cmd = app.add_subcommand("view", "Interactive viewer in the browser (tetvr view MESH --help for its options)");
  cmd->allow_extras();
  cmd->prefix_command();
}

}  // namespace tetvr::cli
