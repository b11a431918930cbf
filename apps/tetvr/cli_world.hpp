// The CLI's transport over MPI_COMM_WORLD (a serial one without MPI), made once by main().
#pragma once
#include <string>

#include "tetvr/transport.hpp"

namespace tetvr::cli {

Transport& world();
// The MPI library's version, or that the CLI was built without MPI.
std::string mpiVersion();

}  // namespace tetvr::cli
