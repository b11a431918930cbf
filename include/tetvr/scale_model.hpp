// The scale model behind `tetvr simulate`: computes, without MPI, exactly what
// each of P ranks does in a frame. Cell i belongs to rank i mod P, and a
// cell's segments do not depend on which rank projects it (canonical,
// bit-exact projection), so one serial pass over the cells gives, for any P
// and interleave, every rank's cells, segments generated, segments merged
// into its pixels, segments and messages sent (a message per full buffer of
// `depth` segments per destination, plus the last partial one). With T
// threads per rank, each thread's share too: the cells it sets up (those
// whose rows touch its bands; a cell spanning several threads' bands is set
// up by each), the segments it makes, and its own message stream to each
// destination.
//
// Memory: each rank's predicted peak resident bytes (MemoryModel), from its
// cells, the nodes they use and its share of the image, with per-cell and
// per-node costs measured on this renderer (bench/big_mesh.sh, docs/
// performance.md "Big meshes"). A configuration bigger than the measured
// mesh (`tetvr simulate --cells 1e9`) is extrapolated: the mesh refined k
// times, each rank's cells and nodes k times its share of the measured
// mesh's, its segments k^(1/3) times (a ray crosses k^(1/3) as many cells;
// measured on the wing: 1M to 10M cells, 43.3M to 93.6M segments, 2.16x
// for 10^(1/3) = 2.15).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "tetvr/camera.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/transfer.hpp"

namespace tetvr {

struct ModelRank {
  uint64_t cells = 0, segments = 0, mergedIn = 0, sent = 0, messages = 0, bytesSent = 0;
  uint64_t nodes = 0;      // the nodes its cells use (ScaleModel::countNodes; 0 if not counted)
  uint64_t peakBytes = 0;  // predicted peak resident memory (MemoryModel; 0 if not predicted)
  int peakStage = 0;       // where: 0 reading, 1 set-up, 2 frame
};

// A rank's peak resident bytes in each stage of a run, a linear function of
// what it holds: base + perCell cells + perNode nodes (+ the image's buffers
// in the frame, estimateImageBytes). perNode is counted from the renderer's
// arrays at the stage's peak; perCell and base were measured: the stage
// peaks of `tetvr render --stats` (one process, the wing at 991,624 and
// 10,009,675 tets, 176,273 and 1,720,117 nodes, iso 800x800, 2 threads) less
// the nodes' and the image's share, fitted through both (docs/performance.md
// "Big meshes"; tests/unit/memory_model_test.cpp checks a small run).
struct MemoryModel {
  // Reading a rank's cells (its pieces of a .pvtu): the reader's grid
  // (int64 connectivity and offsets, double points and values) and the
  // TetMesh made from it; a node: 24 + 8 per array in the grid, 16 in the mesh.
  double readBase = 18.9e6, readPerCell = 57.7, readPerNode = 56;
  // Set-up: the cells, the k-d order and, for a moment, the reordered cells;
  // a node: 16 in the mesh, 4 + 4 in the route.
  double setupBase = 23.0e6, setupPerCell = 48.3, setupPerNode = 24;
  // The frame: the cells, the k-d order, the threads' bins; a node: its 24
  // and 33 projected (32 + a byte).
  double frameBase = 62.6e6, framePerCell = 28.5, framePerNode = 57;
  std::array<double, 3> stages(double cells, double nodes, double imageBytes) const {
    return {readBase + readPerCell * cells + readPerNode * nodes, setupBase + setupPerCell * cells + setupPerNode * nodes,
            frameBase + framePerCell * cells + framePerNode * nodes + imageBytes};
  }
};

struct ModelThread {
  uint64_t setups = 0, segments = 0;
};

struct ModelResult {
  int ranks = 1;
  int threads = 1, bandRows = 0;
  std::vector<ModelThread> perThread;  // rank r's thread t at r * threads + t
  uint64_t setups = 0, duplicatedSetups = 0;
  double threadImbalance = 1;  // max / mean over all threads of segments made
  Interleave interleave = Interleave::Scanline;
  int depth = 1;
  std::vector<ModelRank> perRank;
  double scanImbalance = 1, mergeImbalance = 1;  // max / mean of segments generated, merged in
  double meanBytesSent = 0, maxBytesSent = 0, meanMessages = 0;
};

class ScaleModel {
 public:
  // One serial scan-conversion pass over all cells (in their original order).
  ScaleModel(const TetMesh& mesh, const Camera& camera, const TransferFunction& tf, int width, int height);
  // depth 0: the renderer's default for P (RenderOptions::bufferDepthFor).
  // threads > 1: the bands of RenderOptions::bandRowsFor (bandRows 0) or of bandRows rows.
  ModelResult predict(int ranks, Interleave interleave, int depth, int threads = 1, int bandRows = 0) const;
  // Each rank's nodes (those its cells use, cell i on rank i mod P) into
  // `r.perRank`, and its predicted peak memory for `memory` with the
  // configuration scaled `refine` times (1: the mesh as it is; see above).
  static void countNodes(const TetMesh& mesh, ModelResult& r);
  void predictMemory(ModelResult& r, const MemoryModel& memory, double refine = 1) const;
  uint64_t totalSegments() const { return m_pixel.size(); }
  // Of the cells and segments, those of hexahedra, voxels, wedges and pyramids.
  uint64_t nativeCells() const { return m_nativeCells; }
  uint64_t nativeSegments() const { return m_nativeSegments; }

 private:
  int m_W, m_H;
  size_t m_cells;
  std::vector<uint32_t> m_cell;   // per segment: the generating cell's index
  std::vector<uint32_t> m_pixel;  // per segment: packed pixel
  // Per cell: the rows of its screen box, kCulled (none) or kClipped (every thread clips it).
  static constexpr int32_t kCulled = -1, kClipped = -2;
  std::vector<int32_t> m_rowLo, m_rowHi;
  uint64_t m_nativeCells = 0, m_nativeSegments = 0;
};

}  // namespace tetvr
