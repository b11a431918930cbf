// The segment exchange and its termination, at P ranks on threads (the
// in-process transport): every segment pushed is delivered exactly once to
// its destination, whatever the buffer depth and number of buffers, with
// checkpoints in between, and finish() returns on every rank only when all
// of them have arrived.
#include "comm/segment_exchange.hpp"

#include <gtest/gtest.h>

#include <mutex>
#include <random>

#include "comm/local_transport.hpp"

using namespace tetvr;

struct ExchangeCase {
  int ranks, depth, buffers, perRank;
};

class SegmentExchangeTest : public ::testing::TestWithParam<ExchangeCase> {};

TEST_P(SegmentExchangeTest, DeliversEverySegmentOnce) {
  const ExchangeCase c = GetParam();
  // seen[d][s * perRank + i]: times rank d received segment i of rank s.
  std::vector<std::vector<int>> seen(size_t(c.ranks), std::vector<int>(size_t(c.ranks * c.perRank), 0));
  std::vector<std::vector<int>> sentTo(size_t(c.ranks), std::vector<int>(size_t(c.perRank), -1));
  comm::LocalGroup::run(c.ranks, [&](Transport& t) {
    const int me = t.rank();
    auto& mine = seen[size_t(me)];
    comm::ExchangeOptions o;
    o.depth = c.depth;
    o.buffers = c.buffers;
    // Each source's frontier: a bound below everything it still sends here.
    std::vector<uint32_t> frontier(size_t(c.ranks), 0);
    comm::SegmentExchange ex(t, o, [&](int source, const RaySegment* s, size_t n, uint32_t f) {
      ASSERT_TRUE(source >= 0 && source < c.ranks && source != me) << "source " << source;
      for (size_t i = 0; i < n; ++i) {
        ASSERT_GE(s[i].order, frontier[size_t(source)]) << "a segment below its source's frontier";
        ++mine[s[i].order];
      }
      ASSERT_GE(f, frontier[size_t(source)]) << "a frontier went back";
      if (n) {
        ASSERT_GE(f, s[n - 1].order);
      }
      frontier[size_t(source)] = f;
    });
    for (int frame = 0; frame < 2; ++frame) {  // the exchange is reused from frame to frame
      std::fill(mine.begin(), mine.end(), 0);
      std::fill(frontier.begin(), frontier.end(), 0);
      ex.beginFrame(nullptr);
      std::mt19937 rng(unsigned(me * 31 + frame));
      for (int i = 0; i < c.perRank; ++i) {
        int dest = int(rng() % unsigned(c.ranks - 1));
        if (dest >= me) ++dest;  // never this rank
        sentTo[size_t(me)][size_t(i)] = dest;
        RaySegment s{};
        s.pixel = uint32_t(i);
        s.order = uint32_t(me * c.perRank + i);
        ex.push(dest, s);
        if (i % 97 == 0) ex.poll();
        if (i == c.perRank / 2) ex.checkpoint(uint32_t(me * c.perRank + i + 1));
      }
      ex.finish();
      EXPECT_EQ(ex.counters().segmentsSent, uint64_t(c.perRank));
      t.barrier();  // every rank's record is complete
      for (int s = 0; s < c.ranks; ++s)
        for (int i = 0; i < c.perRank; ++i) {
          const int want = sentTo[size_t(s)][size_t(i)] == me ? 1 : 0;
          ASSERT_EQ(mine[size_t(s * c.perRank + i)], want)
              << "segment " << i << " of rank " << s << " at rank " << me << ", frame " << frame;
        }
      t.barrier();
    }
  });
}

INSTANTIATE_TEST_SUITE_P(Settings, SegmentExchangeTest,
                         ::testing::Values(ExchangeCase{2, 1, 1, 500}, ExchangeCase{2, 400, 2, 5000},
                                           ExchangeCase{3, 7, 2, 2000}, ExchangeCase{4, 1, 3, 800},
                                           ExchangeCase{5, 25, 2, 3000}, ExchangeCase{7, 3, 1, 600}),
                         [](const auto& i) {
                           return "np" + std::to_string(i.param.ranks) + "_depth" + std::to_string(i.param.depth) +
                                  "_buffers" + std::to_string(i.param.buffers);
                         });
