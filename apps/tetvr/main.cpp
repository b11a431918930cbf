// tetvr: parallel cell-projection volume renderer for tetrahedral meshes.
// Built with MPI (TETVR_CLI_MPI) it runs as one process or under mpiexec;
// built without (-DTETVR_MPI=OFF), as one process with its threads.
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include "cli_world.hpp"
#include "commands.hpp"
#include "tetvr/types.hpp"
#if TETVR_CLI_MPI
#include <mpi.h>

#include "tetvr/mpi.hpp"
#endif

namespace tetvr::cli {
namespace {
Transport* g_world = nullptr;
}
Transport& world() { return *g_world; }
std::string mpiVersion() {
#if TETVR_CLI_MPI
  return mpiLibraryVersion();
#else
  return "none (built without MPI: -DTETVR_MPI=OFF)";
#endif
}
}  // namespace tetvr::cli

namespace {
#if TETVR_CLI_MPI
// MPI_Init_thread / MPI_Finalize around the program. The renderer's threads
// each drive their own exchange, so ask for MPI_THREAD_MULTIPLE; with less,
// ranks draw with one thread (Transport::concurrent).
struct MpiSession {
  MpiSession(int* argc, char*** argv) {
    int done = 0;
    MPI_Initialized(&done);
    int provided = 0;
    if (!done) MPI_Init_thread(argc, argv, MPI_THREAD_MULTIPLE, &provided);
  }
  ~MpiSession() {
    int fin = 0;
    MPI_Finalized(&fin);
    if (!fin) MPI_Finalize();
  }
};
#else
// Without MPI each process would render the whole image on its own: under
// a launcher that starts several (its environment says how many), refuse.
int launchedRanks() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"})
    if (const char* s = std::getenv(v); s && std::atoi(s) > 1) return std::atoi(s);
  return 1;
}
int launchedRank() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (const char* s = std::getenv(v)) return std::atoi(s);
  return 0;
}
#endif
}  // namespace

int main(int argc, char** argv) {
  // The viewer is a Python program: hand it over before MPI starts here.
  if (argc > 1 && std::string(argv[1]) == "view") return tetvr::cli::execViewer(argc, argv);
  int rank = 0, size = 1;
#if TETVR_CLI_MPI
  MpiSession mpi(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
#else
  if (const int n = launchedRanks(); n > 1) {
    if (launchedRank() == 0)
      std::cerr << "tetvr: error: this tetvr was built without MPI (-DTETVR_MPI=OFF): it runs as one process "
                   "(--threads N), not under mpiexec ("
                << n << " processes)\n";
    return 2;
  }
#endif
  int code = 0;
  {
#if TETVR_CLI_MPI
    auto world = tetvr::makeMpiTransport(MPI_COMM_WORLD);
#else
    auto world = std::make_unique<tetvr::SerialTransport>();
#endif
    tetvr::cli::g_world = world.get();
    CLI::App app{"tetvr: exact cell-projection volume rendering of unstructured tetrahedral meshes"};
    app.require_subcommand(1);
    tetvr::cli::addRender(app);
    tetvr::cli::addInfo(app);
    tetvr::cli::addGenerate(app);
    tetvr::cli::addDiff(app);
    tetvr::cli::addSimulate(app);
    tetvr::cli::addPlot(app);
    tetvr::cli::addSplit(app);
    tetvr::cli::addView(app);
    // Exit codes (docs/cli.md): 0 success (and --help), 1 an internal error,
    // 2 bad input or options, 3 out of memory, 4 an output or input that
    // could not be written or read.
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      const int rc = rank == 0 ? app.exit(e) : e.get_exit_code();
      code = rc == 0 ? 0 : 2;
    } catch (const std::exception& e) {
      // Errors every rank raised together end each rank cleanly (rank 0 says
      // why); an error met on one rank ends the whole job, or the others
      // would wait for it.
      const bool shared = size == 1 || dynamic_cast<const tetvr::SharedError*>(&e) != nullptr;
      code = dynamic_cast<const tetvr::MemoryError*>(&e) || dynamic_cast<const std::bad_alloc*>(&e) ? 3
             : dynamic_cast<const tetvr::IoError*>(&e)                                           ? 4
             : dynamic_cast<const tetvr::InputError*>(&e)                                        ? 2
                                                                                                  : 1;
      const std::string what = dynamic_cast<const std::bad_alloc*>(&e) ? "out of memory" : e.what();
      if (shared) {
        if (rank == 0) std::cerr << "tetvr: error: " << what << "\n";
      } else {
        std::cerr << "tetvr: error: " << what << (size > 1 ? " (rank " + std::to_string(rank) + ")" : "") << "\n";
#if TETVR_CLI_MPI
        if (size > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
      }
    }
    tetvr::cli::g_world = nullptr;
  }
  return code;
}
