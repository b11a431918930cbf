// One wrapper for every MPI call: throws with the call's name and MPI_Error_string.
#pragma once
#include <mpi.h>

#include <stdexcept>
#include <string>

namespace tetvr::comm {

inline void checkMpi(int rc, const char* call) {
  if (rc == MPI_SUCCESS) return;
  char msg[MPI_MAX_ERROR_STRING];
  int n = 0;
  MPI_Error_string(rc, msg, &n);
  throw std::runtime_error(std::string(call) + " failed: " + std::string(msg, size_t(n)));
}

}  // namespace tetvr::comm
