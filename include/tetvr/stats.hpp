// Run statistics: every rank's FrameStats gathered on rank 0, the stats file
// (the "tetvr-stats/1" JSON schema of docs/stats.md) and the end-of-run table.
#pragma once
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "tetvr/renderer.hpp"
#include "tetvr/transport.hpp"

namespace tetvr {

namespace stats {
// The end-of-run table's sums over frames (per rank, per thread): what the
// table needs, in memory that does not grow with the frames.
struct Breakdown {
  size_t frames = 0, ranks = 0, threads = 0;
  std::vector<std::array<double, 12>> perRank;  // eleven components and the frame time, summed
  std::vector<std::array<double, 5>> perThread; // scan, merge, busy, set-ups, segments (mean over ranks), summed
  double wall = 0, imbalanceSum = 0, imbalanceMax = 0, setups = 0, setupsAgain = 0;
  void add(const std::vector<FrameStats>& ranksOfFrame);
};
}  // namespace stats

class StatsRecorder {
 public:
  // What becomes of each frame's details (its JSON in the stats file):
  // Memory keeps them (json() returns them), Spill streams them to an
  // anonymous temporary file that write() copies into the stats file, None
  // drops them (a run without --stats). The table's sums are kept in all three.
  enum class FrameLog { Memory, Spill, None };
  explicit StatsRecorder(FrameLog log = FrameLog::Memory);
  ~StatsRecorder();
  StatsRecorder(const StatsRecorder&) = delete;
  StatsRecorder& operator=(const StatsRecorder&) = delete;

  // Collective: gathers every rank's stats of one frame on rank 0. `extra`
  // (the camera, a time step, a field) goes into the frame's JSON.
  void addFrame(Transport& transport, const FrameStats& mine, const nlohmann::json& extra = {});
  // Collective: each rank's peak memory and host, once at the end of a run.
  void addRanks(Transport& transport);
  size_t frames() const { return m_breakdown.frames; }
  // The slowest rank's frame time, summed over frames (rank 0).
  double seconds() const { return m_seconds; }
  // Rank 0: the stats document. `info` holds what the caller knows of the
  // run (mesh, field, settings); the frames (FrameLog::Memory; Spill: read
  // back from the spill file; None: none), the ranks and the machine are added.
  nlohmann::json json(const nlohmann::json& info) const;
  // Rank 0: writes the document to `path` (the frames copied from the spill
  // file one by one, never all in memory); throws IoError if it cannot.
  void write(const std::string& path, const nlohmann::json& info) const;
  // Rank 0: per component min / mean / max over ranks (summed over frames),
  // load imbalance (max / mean), frames per second.
  std::string table() const;

 private:
  nlohmann::json document(const nlohmann::json& info, bool withFrames) const;
  FrameLog m_log;
  std::FILE* m_spill = nullptr;
  stats::Breakdown m_breakdown;
  nlohmann::json m_frameJson = nlohmann::json::array();  // FrameLog::Memory
  nlohmann::json m_machine;
  double m_seconds = 0;
};

// One rank's frame as JSON (the stats file's "ranks" entries).
nlohmann::json frameStatsJson(const FrameStats& s, int rank);
// The JSON fields of the render settings; with `setup`, the threads and band
// rows the renderer chose (else the options' values, 0: automatic).
nlohmann::json settingsJson(const RenderOptions& o, int ranks, const SetupStats* setup = nullptr);
std::string cpuModel();
// The set-up's parts (the stats file's "setup": seconds of each stage).
nlohmann::json setupPartsJson(const SetupStats& setup);
// Collective: each rank's peak resident bytes in the stages of a run
// (`peaks`: reading, set-up, first frame; stagePeakBytes), with the cells it
// read and the cells it draws; the stats file's "memory" on rank 0 (per
// rank, per cell; empty elsewhere).
nlohmann::json memoryStagesJson(Transport& transport, const std::array<double, 3>& peaks, double readCells,
                                double cells);

}  // namespace tetvr
