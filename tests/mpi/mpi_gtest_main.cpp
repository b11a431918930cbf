// The MPI main of the GoogleTest MPI checks (see mpi_gtest_main.hpp).
#include "mpi_gtest_main.hpp"

#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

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
// Every test may be collective, so a rank that leaves a test early (a fatal
// failure: an ASSERT, or an exception in its setup such as a missing file)
// would leave the others waiting in the test's next collective for ever.
// Such a rank prints its message with its rank and the test's name and ends
// the job (MPI_Abort) within seconds.
// (The test's name is kept by the listener: asking GoogleTest for it while it
// reports a failure would wait on its own lock.)
std::string g_currentTest = "(between tests)";
const std::string& currentTest() { return g_currentTest; }

[[noreturn]] void abortJob(int rank, const std::string& what) {
  std::cerr << "rank " << rank << ": " << currentTest() << ": " << what
            << "\nrank " << rank << ": ending every rank (MPI_Abort) rather than leave them waiting\n";
  std::cerr.flush();
  std::fflush(nullptr);
  MPI_Abort(MPI_COMM_WORLD, 2);
  std::abort();  // (MPI_Abort does not return)
}

class AbortOnFatalFailure : public ::testing::EmptyTestEventListener {
 public:
  explicit AbortOnFatalFailure(int rank) : m_rank(rank) {}
  void OnTestStart(const ::testing::TestInfo& t) override {
    g_currentTest = std::string(t.test_suite_name()) + "." + t.name();
  }
  void OnTestEnd(const ::testing::TestInfo&) override { g_currentTest = "(between tests)"; }
  void OnTestPartResult(const ::testing::TestPartResult& r) override {
    if (r.fatally_failed())
      abortJob(m_rank, std::string(r.file_name() ? r.file_name() : "") + ":" + std::to_string(r.line_number()) +
                           ": a fatal failure (above)");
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
  // An exception leaves the test body to the catch below (not GoogleTest's,
  // which would go on to the next test while the other ranks wait).
  GTEST_FLAG_SET(catch_exceptions, false);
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
    ::testing::UnitTest::GetInstance()->listeners().Append(new tetvr::test::AbortOnFatalFailure(world->rank()));
    int rc = 0;
    try {
      rc = RUN_ALL_TESTS();
    } catch (const std::exception& e) {  // one rank's setup or collective failed: end the job
      tetvr::test::abortJob(world->rank(), e.what());
    } catch (...) {
      tetvr::test::abortJob(world->rank(), "an exception that is not a std::exception");
    }
    MPI_Allreduce(&rc, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (world->rank() == 0)
      std::cout << argv[0] << ": " << (worst ? "FAILED" : "all passed") << " on " << world->size() << " ranks\n";
    tetvr::test::g_world = nullptr;
  }
  MPI_Finalize();
  return worst;
}
