// The CLI's transport over MPI_COMM_WORLD, made once by main().
#pragma once
#include "tetvr/transport.hpp"

namespace tetvr::cli {

Transport& world();

}  // namespace tetvr::cli
