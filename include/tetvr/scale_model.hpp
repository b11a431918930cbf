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
#pragma once
#include <cstdint>
#include <vector>

#include "tetvr/camera.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/renderer.hpp"
#include "tetvr/transfer.hpp"

namespace tetvr {

struct ModelRank {
  uint64_t cells = 0, segments = 0, mergedIn = 0, sent = 0, messages = 0, bytesSent = 0;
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
