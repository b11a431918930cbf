// The stats file of a run: frames gathered on rank 0, the machine, the ranks.
#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "io/output_file.hpp"
#include "stats/frame_report.hpp"
#include "tetvr/stats.hpp"
#include "tetvr/types.hpp"

namespace tetvr {

void StatsRecorder::addFrame(Transport& t, const FrameStats& mine, const nlohmann::json& extra) {
  const size_t T = mine.threads.size(), n = stats::packedFrameStatsSize(T);
  std::vector<double> packed(n);
  stats::packFrameStats(mine, packed.data());
  auto all = t.gather(packed, 0);
  if (t.rank() != 0) return;
  std::vector<FrameStats> ranks;
  nlohmann::json rj = nlohmann::json::array();
  double wall = 0;
  for (int r = 0; r < t.size(); ++r) {
    ranks.push_back(stats::unpackFrameStats(&all[size_t(r) * n], T));
    rj.push_back(frameStatsJson(ranks.back(), r));
    wall = std::max(wall, ranks.back().seconds);
  }
  m_seconds += wall;
  nlohmann::json f = extra.is_object() ? extra : nlohmann::json::object();
  f["frame"] = m_frames.size();
  f["time_s"] = wall;
  f["segments"] = mine.totalSegments;
  f["segments_sent"] = mine.totalSent;
  f["segments_received"] = mine.totalReceived;
  f["peak_unmerged_runs_max"] = mine.maxPeakRuns;
  f["ranks"] = rj;
  m_frameJson.push_back(std::move(f));
  m_frames.push_back(std::move(ranks));
}

void StatsRecorder::addRanks(Transport& t) {
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  double mine[2] = {double(std::hash<std::string>{}(host) % (uint64_t(1) << 52)), double(peakResidentBytes())};
  auto all = t.gather(mine, 0);
  if (t.rank() != 0) return;
  std::vector<double> hosts;
  nlohmann::json peaks = nlohmann::json::array();
  for (int r = 0; r < t.size(); ++r) {
    hosts.push_back(all[size_t(2 * r)]);
    peaks.push_back(uint64_t(all[size_t(2 * r + 1)]));
  }
  std::sort(hosts.begin(), hosts.end());
  m_machine = {{"ranks", t.size()},
               {"hosts", size_t(std::unique(hosts.begin(), hosts.end()) - hosts.begin())},
               {"host", host},
               {"cpu", cpuModel()},
               {"peak_memory_bytes_by_rank", peaks}};
}

nlohmann::json StatsRecorder::json(const nlohmann::json& info) const {
  nlohmann::json j = {{"schema", "tetvr-stats/1"}};
  for (auto& [k, v] : info.items()) j[k] = v;
  nlohmann::json machine = m_machine;
  if (info.contains("machine"))
    for (auto& [k, v] : info["machine"].items()) machine[k] = v;
  j["machine"] = machine;
  j["frames"] = m_frameJson;
  j["time_s"] = m_seconds;
  if (m_machine.contains("peak_memory_bytes_by_rank")) j["peak_memory_bytes_rank0"] = m_machine["peak_memory_bytes_by_rank"][0];
  return j;
}

void StatsRecorder::write(const std::string& path, const nlohmann::json& info) const {
  const std::string text = json(info).dump(2) + "\n";
  io::writeAtomically(path, [&](const std::string& target) {
    std::ofstream out(target);
    if (!out) throw IoError(path + ": cannot write stats");
    out << text;
    out.flush();
    out.close();
    if (!out) throw IoError(path + ": cannot write stats (write failed)");
  });
}

std::string StatsRecorder::table() const { return stats::breakdownTable(m_frames); }

nlohmann::json settingsJson(const RenderOptions& o, int ranks, const SetupStats* setup) {
  return {{"image", {o.width, o.height}},
          {"threads", setup ? setup->threads : o.threads},
          {"band_rows", setup ? setup->bandRows : o.bandRows},
          {"simd", simdPathName(setup ? setup->simd : o.simd)},
          {"regions", o.regions},
          {"interleave", interleaveName(o.interleave)},
          {"distribution", o.distribution == Distribution::AsGiven ? "as_given" : "round_robin"},
          {"buffer_depth", o.bufferDepthFor(ranks)},
          {"buffers", o.buffers},
          {"poll_interval", o.pollInterval},
          {"sync_interval", o.syncInterval},
          {"early_termination", o.earlyTermination}};
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

}  // namespace tetvr
