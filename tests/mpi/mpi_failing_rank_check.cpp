// A rank that fails in a test's setup must end the job, not leave the other
// ranks waiting in the test's collectives (mpi_gtest_main.cpp). Run only by
// ctest's mpi.failing_rank.* cases, which expect this binary to FAIL within
// seconds with the failing rank's message (tests/CMakeLists.txt): rank 1
// reads a mesh that is not there (an exception) or fails an ASSERT, while
// every other rank goes on into a collective that rank 1 never joins.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "mpi/mpi_gtest_main.hpp"
#include "tetvr/mesh.hpp"

using namespace tetvr;

namespace {
void collectiveWork() {
  std::vector<uint64_t> v{1};
  test::world().allreduce(v, ReduceOp::Sum);
  test::world().barrier();
}
}  // namespace

TEST(FailingRank, ThrowsInSetup) {
  if (test::world().rank() == 1) (void)loadTetMesh("no-such-dir/no-such-mesh.vtk", {});
  collectiveWork();
}

TEST(FailingRank, FatalFailureInSetup) {
  ASSERT_NE(test::world().rank(), 1) << "rank 1's setup went wrong";
  collectiveWork();
}
