// The renderer: owns this rank's cells and the k-d tree, renders frames. With
// a Communicator of P > 1 ranks it is the parallel renderer of the paper: the
// image is interleaved over the ranks, segments for other ranks' pixels go
// through the asynchronous exchange, and rank 0 gathers the finished image.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "tetvr/camera.hpp"
#include "tetvr/collective.hpp"
#include "tetvr/image.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/transfer.hpp"

namespace tetvr {

namespace comm {
class Communicator;
}

struct RenderOptions {
  int width = 512, height = 512;
  int regions = 64;                   // k-d tree regions
  double earlyTermination = 0.999999; // a run this opaque hides what is behind it (1: off)
  std::string interleave = "scanline";  // or "pixel"
  int bufferDepth = 0;                // segments per message buffer; 0: auto, 4000 / P in [64, 4000]
  int buffers = 2;                    // buffers per destination
  int pollInterval = 16;              // cells between polls for arrived buffers
  double debugDelayUs = 0;            // tests only: random delays in sends and receives
};

struct FrameStats {
  // This rank.
  uint64_t cells = 0, culledCells = 0, clippedCells = 0, culledRegions = 0;
  uint64_t segments = 0, merges = 0, dropped = 0, composited = 0, peakRuns = 0;
  uint64_t segmentsSent = 0, segmentsReceived = 0, messagesSent = 0, bytesSent = 0, received = 0;
  uint64_t blockedSends = 0;
  double mergeRemoteSeconds = 0, sendWaitSeconds = 0, recvWaitSeconds = 0, syncWaitSeconds = 0, pollSeconds = 0;
  double seconds = 0, projectSeconds = 0, scanSeconds = 0, compositeSeconds = 0, exchangeSeconds = 0,
         gatherSeconds = 0;
  // Over all ranks (equal to this rank's values for one rank).
  uint64_t totalSegments = 0, totalSent = 0, totalReceived = 0, maxPeakRuns = 0, totalStoreReceived = 0;
};

class Renderer {
 public:
  // `mesh`: this rank's cells (all of them for one rank). `comm`: null for a
  // single process.
  Renderer(TetMesh mesh, const RenderOptions& options, comm::Communicator* comm = nullptr);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders a frame; the image is complete on rank 0 (empty elsewhere).
  Image render(const Camera& camera, const TransferFunction& tf, FrameStats* stats = nullptr);
  const TetMesh& mesh() const;
  Bounds bounds() const;  // global bounds of the mesh
  uint64_t treeHash() const;
  int regionCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

// Peak resident memory of this process in bytes (Linux VmHWM), 0 if unknown.
size_t peakResidentBytes();

}  // namespace tetvr
