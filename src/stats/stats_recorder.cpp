// The stats file of a run: frames gathered on rank 0, the machine, the ranks.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>

#include "io/output_file.hpp"
#include "stats/frame_report.hpp"
#include "tetvr/stats.hpp"
#include "tetvr/types.hpp"

namespace tetvr {

StatsRecorder::StatsRecorder(FrameLog log) : m_log(log) {}

StatsRecorder::~StatsRecorder() {
  if (m_spill) std::fclose(m_spill);
}

void StatsRecorder::addFrame(Transport& t, const FrameStats& mine, const nlohmann::json& extra) {
  const size_t T = mine.threads.size(), n = stats::packedFrameStatsSize(T);
  std::vector<double> packed(n);
  stats::packFrameStats(mine, packed.data());
  auto all = t.gather(packed, 0);
  if (t.rank() != 0) return;
  std::vector<FrameStats> ranks;
  double wall = 0;
  for (int r = 0; r < t.size(); ++r) {
    ranks.push_back(stats::unpackFrameStats(&all[size_t(r) * n], T));
    wall = std::max(wall, ranks.back().seconds);
  }
  m_seconds += wall;
  const size_t index = m_breakdown.frames;
  m_breakdown.add(ranks);
  if (m_log == FrameLog::None) return;
  nlohmann::json rj = nlohmann::json::array();
  for (int r = 0; r < t.size(); ++r) rj.push_back(frameStatsJson(ranks[size_t(r)], r));
  nlohmann::json f = extra.is_object() ? extra : nlohmann::json::object();
  f["frame"] = index;
  f["time_s"] = wall;
  f["segments"] = mine.totalSegments;
  f["segments_sent"] = mine.totalSent;
  f["segments_received"] = mine.totalReceived;
  f["peak_unmerged_runs_max"] = mine.maxPeakRuns;
  f["ranks"] = rj;
  if (m_log == FrameLog::Memory) {
    m_frameJson.push_back(std::move(f));
    return;
  }
  // One line per frame in the spill file (deleted by the system when closed).
  if (!m_spill && !(m_spill = std::tmpfile()))
    throw IoError(std::string("cannot create the temporary file for the frames' stats (") + std::strerror(errno) + ")");
  const std::string line = f.dump() + "\n";
  if (std::fwrite(line.data(), 1, line.size(), m_spill) != line.size())
    throw IoError(std::string("cannot write the temporary file for the frames' stats (") + std::strerror(errno) + ")");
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

namespace {
// Calls `f` with each frame's JSON line of a spill file, in order.
void eachSpilledFrame(std::FILE* spill, const std::function<void(const std::string&)>& f) {
  if (!spill) return;
  std::fflush(spill);
  std::rewind(spill);
  std::string line;
  char buf[1 << 16];
  while (std::fgets(buf, sizeof buf, spill)) {
    line += buf;
    if (line.back() != '\n') continue;
    line.pop_back();
    f(line);
    line.clear();
  }
  std::fseek(spill, 0, SEEK_END);
}
}  // namespace

nlohmann::json StatsRecorder::json(const nlohmann::json& info) const { return document(info, true); }

nlohmann::json StatsRecorder::document(const nlohmann::json& info, bool withFrames) const {
  nlohmann::json j = {{"schema", "tetvr-stats/1"}};
  for (auto& [k, v] : info.items()) j[k] = v;
  nlohmann::json machine = m_machine;
  if (info.contains("machine"))
    for (auto& [k, v] : info["machine"].items()) machine[k] = v;
  j["machine"] = machine;
  if (!withFrames) {
    j["frames"] = nullptr;  // (write() splices them in)
  } else if (m_log == FrameLog::Spill) {
    nlohmann::json frames = nlohmann::json::array();
    eachSpilledFrame(m_spill, [&](const std::string& line) { frames.push_back(nlohmann::json::parse(line)); });
    j["frames"] = std::move(frames);
  } else {
    j["frames"] = m_frameJson;
  }
  j["time_s"] = m_seconds;
  if (m_machine.contains("peak_memory_bytes_by_rank")) j["peak_memory_bytes_rank0"] = m_machine["peak_memory_bytes_by_rank"][0];
  return j;
}

void StatsRecorder::write(const std::string& path, const nlohmann::json& info) const {
  // The document without its frames, then the frames spliced in where the
  // placeholder stands: one frame in memory at a time.
  nlohmann::json doc = document(info, m_log != FrameLog::Spill);
  std::string text;
  std::string before, after;
  if (m_log == FrameLog::Spill) {
    // (A placeholder no info value holds: info is the caller's, frames are ours.)
    const std::string placeholder = "@tetvr-frames-" + std::to_string(::getpid()) + "@";
    doc["frames"] = placeholder;
    text = doc.dump(2);
    const std::string mark = "\"" + placeholder + "\"";
    const size_t at = text.find(mark);
    if (at == std::string::npos) throw std::logic_error("stats: frames placeholder lost");
    before = text.substr(0, at), after = text.substr(at + mark.size()) + "\n";
  } else {
    before = doc.dump(2) + "\n";
  }
  io::writeAtomically(path, [&](const std::string& target) {
    std::ofstream out(target);
    if (!out) throw IoError(path + ": cannot write stats (" + std::strerror(errno) + ")");
    out << before;
    if (m_log == FrameLog::Spill) {
      out << "[";
      bool first = true;
      eachSpilledFrame(m_spill, [&](const std::string& line) {
        out << (first ? "\n    " : ",\n    ") << line;
        first = false;
      });
      out << (first ? "]" : "\n  ]") << after;
    }
    out.flush();
    out.close();
    if (!out) throw IoError(path + ": cannot write stats (write failed: " + std::strerror(errno) + ")");
  });
}

std::string StatsRecorder::table() const { return stats::breakdownTable(m_breakdown); }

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
