// GoogleTest under MPI (mpi_gtest_main.cpp): every rank runs the same tests
// in the same order, so each test may be collective; rank 0 reports, the
// other ranks print only their own failures, and the exit code is the worst
// over the ranks. The world's transport for the tests:
#pragma once
#include "tetvr/transport.hpp"

namespace tetvr::test {
Transport& world();
// Arguments left after GoogleTest's own (argv[1..]).
int argCount();
const char* arg(int i);
}  // namespace tetvr::test
