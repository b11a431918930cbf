// tetvr over MPI: the one public header that includes <mpi.h> (as IceT's
// IceTMPI.h beside IceT.h). Link `tetvr::mpi` to use it.
//
//   MPI_Comm sub;  MPI_Comm_split(MPI_COMM_WORLD, colour, key, &sub);
//   auto transport = tetvr::makeMpiTransport(sub);
//   tetvr::Renderer renderer(mesh, options, transport.get());
//
// The transport duplicates the communicator, so tetvr's messages never meet
// the caller's, and it frees the duplicate when destroyed (before
// MPI_Finalize). MPI must be initialised by the caller. A renderer with
// several threads per rank gives each thread a duplicate communicator and
// the threads call MPI at once: that needs MPI_Init_thread with
// MPI_THREAD_MULTIPLE; with a lower level granted the ranks draw with one
// thread each (or, if threads were asked for explicitly, the renderer throws).
#pragma once
#include <mpi.h>

#include <memory>
#include <string>

#include "tetvr/transport.hpp"

namespace tetvr {

std::unique_ptr<Transport> makeMpiTransport(MPI_Comm comm);
// The first line of MPI_Get_library_version.
std::string mpiLibraryVersion();

}  // namespace tetvr
