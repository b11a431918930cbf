// The in-process transport keeps MPI's rules: synchronous sends complete only
// when matched, receives take any source, messages between two ranks never
// overtake, the non-blocking barrier completes when all have entered, the
// collectives combine every rank, and a failing rank ends the others.
#include "comm/local_transport.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <numeric>
#include <thread>

using namespace tetvr;

class LocalTransport : public ::testing::TestWithParam<int> {};

TEST_P(LocalTransport, CollectivesCombineEveryRank) {
  const int P = GetParam();
  comm::LocalGroup::run(P, [&](Transport& t) {
    double v[2] = {double(t.rank()), -double(t.rank())};
    t.allreduceSum(v);
    EXPECT_EQ(v[0], P * (P - 1) / 2.0);
    double lo = t.rank() + 10.0;
    t.allreduceMin({&lo, 1});
    EXPECT_EQ(lo, 10.0);
    auto all = t.gather(std::vector<double>{double(t.rank())}, P - 1);
    if (t.rank() == P - 1) {
      ASSERT_EQ(int(all.size()), P);
      for (int r = 0; r < P; ++r) EXPECT_EQ(all[size_t(r)], r);
    }
    EXPECT_EQ(t.broadcastString(t.rank() == 0 ? "hello" : "", 0), "hello");
    // Rank r sends r + 1 bytes of value r to every rank d.
    std::vector<std::vector<std::byte>> out(static_cast<size_t>(P));
    for (int d = 0; d < P; ++d) out[size_t(d)].assign(size_t(t.rank() + 1), std::byte(t.rank()));
    std::vector<size_t> sizes;
    auto in = t.allToAll(out, &sizes);
    size_t at = 0;
    for (int s = 0; s < P; ++s) {
      ASSERT_EQ(sizes[size_t(s)], size_t(s + 1));
      for (size_t i = 0; i < sizes[size_t(s)]; ++i) EXPECT_EQ(in[at + i], std::byte(s));
      at += sizes[size_t(s)];
    }
    EXPECT_TRUE(t.any(t.rank() == P - 1));
    EXPECT_FALSE(t.any(false));
  });
}

TEST_P(LocalTransport, SynchronousSendsCompleteWhenMatchedAndNeverOvertake) {
  const int P = GetParam();
  if (P < 2) GTEST_SKIP() << "needs two ranks";
  comm::LocalGroup::run(P, [&](Transport& t) {
    constexpr int kTag = 5, kMessages = 20;
    if (t.rank() != 0) {
      std::vector<Request> reqs(kMessages);
      std::vector<int> values(kMessages);
      for (int i = 0; i < kMessages; ++i) {
        values[size_t(i)] = t.rank() * 1000 + i;
        t.issend(reqs[size_t(i)], &values[size_t(i)], sizeof(int), 0, kTag);
      }
      EXPECT_FALSE(t.test(reqs[0])) << "a synchronous send completed before any receive was posted";
      t.barrier();  // rank 0 receives after this
      for (auto& r : reqs)
        while (!t.test(r)) std::this_thread::yield();
    } else {
      t.barrier();
      std::vector<int> next(size_t(P), 0);
      for (int k = 0; k < kMessages * (P - 1); ++k) {
        int v = -1;
        Request r;
        t.irecv(r, &v, sizeof v, kTag);
        size_t bytes = 0;
        while (!t.test(r, &bytes)) std::this_thread::yield();
        EXPECT_EQ(bytes, sizeof(int));
        const int src = v / 1000, i = v % 1000;
        EXPECT_EQ(i, next[size_t(src)]++) << "a message from rank " << src << " overtook an earlier one";
      }
      // Nothing is left: a posted receive is cancelled, not matched.
      int v = 0;
      Request r;
      t.irecv(r, &v, sizeof v, kTag);
      EXPECT_FALSE(t.cancelReceive(r, nullptr));
    }
  });
}

TEST_P(LocalTransport, BarrierCompletesOnlyWhenAllHaveEntered) {
  const int P = GetParam();
  std::atomic<int> entered{0};
  comm::LocalGroup::run(P, [&](Transport& t) {
    if (t.rank() == P - 1)
      while (entered.load() < P - 1) std::this_thread::yield();
    Request r;
    entered.fetch_add(1);
    t.ibarrier(r);
    while (!t.test(r)) std::this_thread::yield();
    EXPECT_EQ(entered.load(), P);
  });
}

TEST_P(LocalTransport, AFailingRankEndsTheOthers) {
  const int P = GetParam();
  EXPECT_THROW(comm::LocalGroup::run(P, [&](Transport& t) {
                 if (t.rank() == P / 2) throw std::runtime_error("rank failed on purpose");
                 t.barrier();  // the others would wait here forever
               }),
               std::runtime_error);
}

INSTANTIATE_TEST_SUITE_P(Ranks, LocalTransport, ::testing::Values(1, 2, 3, 5),
                         [](const auto& p) { return "np" + std::to_string(p.param); });
