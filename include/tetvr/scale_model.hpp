// The scale model behind `tetvr simulate`: computes, without MPI, exactly what
// each of P ranks does in a frame. Cell i belongs to rank i mod P, and a
// cell's segments do not depend on which rank projects it (canonical,
// bit-exact projection), so one serial pass over the cells gives, for any P
// and interleave, every rank's cells, segments generated, segments merged
// into its pixels, segments and messages sent (a message per full buffer of
// `depth` segments per destination, plus the last partial one).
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

struct ModelResult {
  int ranks = 1;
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
  ModelResult predict(int ranks, Interleave interleave, int depth) const;
  uint64_t totalSegments() const { return m_pixel.size(); }

 private:
  int m_W, m_H;
  size_t m_cells;
  std::vector<uint32_t> m_cell;   // per segment: the generating cell's index
  std::vector<uint32_t> m_pixel;  // per segment: packed pixel
};

}  // namespace tetvr
