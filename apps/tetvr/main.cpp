// tetvr: parallel cell-projection volume renderer for tetrahedral meshes.
#include <mpi.h>

#include <iostream>
#include <string>

#include "cli_world.hpp"
#include "commands.hpp"
#include "tetvr/mpi.hpp"
#include "tetvr/types.hpp"

namespace tetvr::cli {
namespace {
Transport* g_world = nullptr;
}
Transport& world() { return *g_world; }
}  // namespace tetvr::cli

namespace {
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
}  // namespace

int main(int argc, char** argv) {
  // The viewer is a Python program: hand it over before MPI starts here.
  if (argc > 1 && std::string(argv[1]) == "view") return tetvr::cli::execViewer(argc, argv);
  MpiSession mpi(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int code = 0;
  {
    auto world = tetvr::makeMpiTransport(MPI_COMM_WORLD);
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
        if (size > 1) MPI_Abort(MPI_COMM_WORLD, code);
      }
    }
    tetvr::cli::g_world = nullptr;
  }
  return code;
}
