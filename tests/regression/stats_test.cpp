// The stats file: its schema (docs/stats.md), the invariants of its counters,
// components that tile each rank's frame, and `tetvr plot` on a stored file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "test_util.hpp"

namespace {

const char* kComponents[] = {"t_init", "t_scvt", "t_merge", "t_misc",    "t_copy",   "t_poll",
                             "t_send", "t_recv", "send_wait", "recv_wait", "sync_wait"};
const char* kCounters[] = {"cells_projected", "cells_culled", "cells_clipped", "regions_culled", "segments_generated",
                           "segments_sent", "segments_received", "segments_merged_in", "merges", "segments_dropped",
                           "runs_composited", "messages_sent", "bytes_sent", "blocked_sends", "peak_unmerged_runs",
                           "peak_memory_bytes", "peak_unmerged_share"};

// Checks the documented schema and the invariants; returns the rank count.
int checkStats(const nlohmann::json& j) {
  EXPECT_EQ(j.at("schema"), "tetvr-stats/1");
  for (const char* k : {"mesh", "field", "cells", "settings", "machine", "distribution", "frames", "time_s"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"image", "regions", "interleave", "buffer_depth", "buffers", "poll_interval"})
    EXPECT_TRUE(j.at("settings").contains(k)) << k;
  for (const char* k : {"ranks", "hosts", "mpi", "cpu"}) EXPECT_TRUE(j.at("machine").contains(k)) << k;
  int P = j.at("machine").at("ranks");
  for (auto& f : j.at("frames")) {
    EXPECT_EQ(int(f.at("ranks").size()), P);
    uint64_t generated = 0, mergedIn = 0, sent = 0, received = 0, merges = 0, dropped = 0, composited = 0;
    for (auto& r : f.at("ranks")) {
      double sum = 0;
      for (const char* c : kComponents) sum += r.at("components").at(c).get<double>();
      EXPECT_NEAR(sum, r.at("wall_s").get<double>(), 0.02 * r.at("wall_s").get<double>() + 2e-4);
      for (const char* c : kCounters) EXPECT_TRUE(r.at("counters").contains(c)) << c;
      auto& k = r.at("counters");
      generated += k.at("segments_generated").get<uint64_t>();
      mergedIn += k.at("segments_merged_in").get<uint64_t>();
      sent += k.at("segments_sent").get<uint64_t>();
      received += k.at("segments_received").get<uint64_t>();
      merges += k.at("merges").get<uint64_t>();
      dropped += k.at("segments_dropped").get<uint64_t>();
      composited += k.at("runs_composited").get<uint64_t>();
      EXPECT_EQ(k.at("bytes_sent").get<uint64_t>(), 32 * k.at("segments_sent").get<uint64_t>());
      if (j.at("settings").contains("threads")) {  // the threads' share of the rank's work
        const auto& th = r.at("threads");
        EXPECT_EQ(int(th.size()), j.at("settings").at("threads").get<int>());
        uint64_t segs = 0, setups = 0;
        double busyMax = 0, busySum = 0;
        for (auto& t : th) {
          for (const char* c : {"thread", "t_scvt", "t_merge", "busy_s", "cells_set_up", "segments_generated"})
            EXPECT_TRUE(t.contains(c)) << c;
          segs += t.at("segments_generated").get<uint64_t>();
          setups += t.at("cells_set_up").get<uint64_t>();
          busyMax = std::max(busyMax, t.at("busy_s").get<double>());
          busySum += t.at("busy_s").get<double>();
          EXPECT_LE(t.at("t_scvt").get<double>() + t.at("t_merge").get<double>(), t.at("busy_s").get<double>() + 1e-4);
        }
        EXPECT_EQ(segs, k.at("segments_generated").get<uint64_t>());
        EXPECT_EQ(setups, k.at("cells_set_up").get<uint64_t>());
        EXPECT_LE(k.at("cells_set_up_again").get<uint64_t>(), setups);
        EXPECT_NEAR(r.at("thread_imbalance").get<double>(), busySum > 0 ? busyMax / (busySum / double(th.size())) : 1, 1e-9);
      }
    }
    EXPECT_EQ(sent, received);                           // nothing lost in the exchange
    EXPECT_EQ(generated, mergedIn);                      // every segment reached its pixel's owner
    EXPECT_EQ(generated, merges + dropped + composited);  // and was merged, dropped or composited
    EXPECT_EQ(f.at("segments").get<uint64_t>(), generated);
  }
  return P;
}

int run(const std::string& cmd) {
  int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

}  // namespace

TEST(Stats, StoredFileFollowsTheSchema) {
  std::ifstream in(std::string(TETVR_TEST_DATA) + "/stats_post_np3.json");
  ASSERT_TRUE(in) << "stored stats file";
  EXPECT_EQ(checkStats(nlohmann::json::parse(in)), 3);
}

TEST(Stats, FreshSingleRankRunFollowsTheSchema) {
  std::string s = tetvr::test::outputPath("stats_fresh.json");
  ASSERT_EQ(run(std::string(TETVR_CLI) + " render " + tetvr::test::dataPath("vtk_post_small/post.vtk") +
                " --size 64x64 --view +x,iso --out '' --no-table --stats " + s + " 2>/dev/null"),
            0);
  std::ifstream in(s);
  EXPECT_EQ(checkStats(nlohmann::json::parse(in)), 1);
}

TEST(Stats, FreshThreadedRunFollowsTheSchema) {
  std::string s = tetvr::test::outputPath("stats_threads.json");
  ASSERT_EQ(run(std::string(TETVR_CLI) + " render " + tetvr::test::dataPath("vtk_post_small/post.vtk") +
                " --size 64x64 --view +x,iso --threads 3 --out '' --no-table --stats " + s + " 2>/dev/null"),
            0);
  std::ifstream in(s);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("settings").at("threads"), 3);
  EXPECT_GE(j.at("settings").at("band_rows").get<int>(), 1);
  EXPECT_EQ(checkStats(j), 1);
}

TEST(Stats, PlotMakesTheChartsFromAStoredFile) {
  std::string out = tetvr::test::outputPath("plots");
  std::filesystem::remove_all(out);
  std::string file = std::string(TETVR_TEST_DATA) + "/stats_post_np3.json";
  ASSERT_EQ(run(std::string(TETVR_CLI) + " plot " + file + " --out " + out + " > /dev/null"), 0);
  for (const char* name : {"per_rank_breakdown", "merge_by_rank", "scaling", "imbalance"})
    for (const char* ext : {".png", ".svg"}) {
      auto p = out + "/" + name + ext;
      EXPECT_TRUE(std::filesystem::exists(p)) << p;
    }
  // The charts' content (their SVG text): axes, one tick per rank, the
  // title from the run, a series per component.
  auto texts = [&](const char* name) {
    std::ifstream in(out + "/" + name + ".svg");
    std::string svg((std::istreambuf_iterator<char>(in)), {}), all;
    for (size_t at = svg.find("<text"); at != std::string::npos; at = svg.find("<text", at + 1)) {
      const size_t open = svg.find('>', at), close = svg.find("</text>", open);
      if (open == std::string::npos || close == std::string::npos) break;
      all += "|" + svg.substr(open + 1, close - open - 1);
    }
    return all + "|";
  };
  const std::string breakdown = texts("per_rank_breakdown");
  for (const char* want : {"|rank|", "|time per frame (s), mean over frames|", "|0|", "|1|", "|2|", "3 ranks, scanline interleave",
                           "|t_init|", "|t_scvt|", "|t_merge|", "|t_misc|", "|t_copy|", "|t_poll|", "|t_send|", "|t_recv|",
                           "|send_wait|", "|recv_wait|", "|sync_wait|"})
    EXPECT_NE(breakdown.find(want), std::string::npos) << "per_rank_breakdown.svg lacks " << want << ": " << breakdown;
  EXPECT_EQ(breakdown.find("|3|"), std::string::npos) << "a tick for a fourth rank: " << breakdown;
  const std::string merge = texts("merge_by_rank");
  EXPECT_NE(merge.find("merge time per frame (s)"), std::string::npos) << merge;
  EXPECT_NE(merge.find("segments merged into the rank's pixels (millions)"), std::string::npos) << merge;
  const std::string scaling = texts("scaling");
  for (const char* want : {"|ranks P|", "|mean frame time (s)|", "|speedup|", "|ideal|"})
    EXPECT_NE(scaling.find(want), std::string::npos) << "scaling.svg lacks " << want << ": " << scaling;
}
