// Run statistics: every rank's FrameStats gathered on rank 0, the stats file
// (the "tetvr-stats/1" JSON schema of docs/stats.md) and the end-of-run table.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tetvr/renderer.hpp"
#include "tetvr/transport.hpp"

namespace tetvr {

class StatsRecorder {
 public:
  // Collective: gathers every rank's stats of one frame on rank 0. `extra`
  // (the camera, a time step, a field) goes into the frame's JSON.
  void addFrame(Transport& transport, const FrameStats& mine, const nlohmann::json& extra = {});
  // Collective: each rank's peak memory and host, once at the end of a run.
  void addRanks(Transport& transport);
  size_t frames() const { return m_frames.size(); }
  // The slowest rank's frame time, summed over frames (rank 0).
  double seconds() const { return m_seconds; }
  // Rank 0: the stats document. `info` holds what the caller knows of the
  // run (mesh, field, settings); the frames, the ranks and the machine are added.
  nlohmann::json json(const nlohmann::json& info) const;
  // Rank 0: writes json(info) to `path`; throws InputError if it cannot.
  void write(const std::string& path, const nlohmann::json& info) const;
  // Rank 0: per component min / mean / max over ranks (summed over frames),
  // load imbalance (max / mean), frames per second.
  std::string table() const;

 private:
  std::vector<std::vector<FrameStats>> m_frames;  // [frame][rank], rank 0 only
  nlohmann::json m_frameJson = nlohmann::json::array();
  nlohmann::json m_machine;
  double m_seconds = 0;
};

// One rank's frame as JSON (the stats file's "ranks" entries).
nlohmann::json frameStatsJson(const FrameStats& s, int rank);
// The JSON fields of the render settings; with `setup`, the threads and band
// rows the renderer chose (else the options' values, 0: automatic).
nlohmann::json settingsJson(const RenderOptions& o, int ranks, const SetupStats* setup = nullptr);
std::string cpuModel();

}  // namespace tetvr
