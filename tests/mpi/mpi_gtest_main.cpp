// The MPI main of the GoogleTest MPI checks (see mpi_gtest_main.hpp).
#include "mpi_gtest_main.hpp"

#include <gtest/gtest.h>
#include <mpi.h>

#include <iostream>
#include <memory>

#include "tetvr/mpi.hpp"

namespace tetvr::test {
namespace {
Transport* g_world = nullptr;
int g_argc = 0;
char** g_argv = nullptr;

// On ranks other than 0: only failures, each with its rank.
class RankFailurePrinter : public ::testing::EmptyTestEventListener {
 public:
  explicit RankFailurePrinter(int rank) : m_rank(rank) {}
  void OnTestPartResult(const ::testing::TestPartResult& r) override {
    if (r.failed())
      std::cerr << "rank " << m_rank << ": " << (r.file_name() ? r.file_name() : "") << ":" << r.line_number() << ": "
                << r.summary() << "\n";
  }

 private:
  int m_rank;
};
}  // namespace

Transport& world() { return *g_world; }
int argCount() { return g_argc; }
const char* arg(int i) { return g_argv[i]; }

}  // namespace tetvr::test

int main(int argc, char** argv) {
  int provided = 0;  // the renderer's threads each call MPI
  MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
  ::testing::InitGoogleTest(&argc, argv);
  tetvr::test::g_argc = argc, tetvr::test::g_argv = argv;
  int worst = 0;
  {
    auto world = tetvr::makeMpiTransport(MPI_COMM_WORLD);
    tetvr::test::g_world = world.get();
    if (world->rank() != 0) {
      auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
      delete listeners.Release(listeners.default_result_printer());
      listeners.Append(new tetvr::test::RankFailurePrinter(world->rank()));
    }
    int rc = 0;
    try {
      rc = RUN_ALL_TESTS();
    } catch (const std::exception& e) {  // a collective that failed on one rank: end the job
      std::cerr << "rank " << world->rank() << ": " << e.what() << "\n";
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
    MPI_Allreduce(&rc, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (world->rank() == 0)
      std::cout << argv[0] << ": " << (worst ? "FAILED" : "all passed") << " on " << world->size() << " ranks\n";
    tetvr::test::g_world = nullptr;
  }
  MPI_Finalize();
  return worst;
}
