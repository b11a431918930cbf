// tetvr: parallel cell-projection volume renderer for tetrahedral meshes.
#include <mpi.h>

#include <iostream>

#include "comm/communicator.hpp"
#include "commands.hpp"
#include "tetvr/types.hpp"

int main(int argc, char** argv) {
  tetvr::comm::MpiSession mpi(&argc, &argv);
  tetvr::comm::Communicator world;
  CLI::App app{"tetvr: exact cell-projection volume rendering of unstructured tetrahedral meshes"};
  app.require_subcommand(1);
  tetvr::cli::addRender(app);
  tetvr::cli::addInfo(app);
  tetvr::cli::addGenerate(app);
  tetvr::cli::addDiff(app);
  tetvr::cli::addSimulate(app);
  tetvr::cli::addPlot(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return world.rank() == 0 ? app.exit(e) : (e.get_exit_code());
  } catch (const tetvr::InputError& e) {
    // Input errors are raised alike on every rank (settings) or broadcast from
    // rank 0 (files): every rank exits cleanly, rank 0 says why.
    if (world.rank() == 0) std::cerr << "tetvr: error: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "tetvr: error: out of memory (rank " << world.rank() << ")\n";
    if (world.size() > 1) MPI_Abort(MPI_COMM_WORLD, 3);
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "tetvr: error: " << e.what() << " (rank " << world.rank() << ")\n";
    if (world.size() > 1) MPI_Abort(MPI_COMM_WORLD, 1);
    return 1;
  }
  return 0;
}
