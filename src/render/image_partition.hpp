// Which rank owns which pixel (section 3): scanline interleaving (row y to
// rank y mod P) or a pixel interleave, (x + y q) mod P with q = floor(sqrt(P)),
// which spreads any q x q block of pixels over q^2 ranks (hot spots). Each rank
// keeps run lists only for its own pixels, numbered in raster order. A
// rank's thread numbers only the pixels of its rows (RowBands).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "render/row_bands.hpp"
#include "tetvr/renderer.hpp"

namespace tetvr::render {

class ImagePartition {
 public:
  // `rows`: number only the pixels of these rows (local indices then count
  // this thread's pixels; owner() is unchanged).
  ImagePartition(int width, int height, int ranks, int rank, Interleave mode, const RowBands& rows = {});
  int owner(uint32_t x, uint32_t y) const {
    if (m_mode == Interleave::Scanline) return m_rowOwner[y];
    return int((x + m_rowShift[y]) % uint32_t(m_P));
  }
  // Local index of pixel (x, y) on its owner `rank` (only valid for this rank's pixels).
  uint32_t local(uint32_t x, uint32_t y) const {
    if (m_mode == Interleave::Scanline) return m_rowBase[y] + x;
    return m_rowBase[y] + (x - m_rowFirst[y]) / uint32_t(m_P);
  }
  size_t ownedCount() const { return m_owned; }
  // The column of the i-th owned pixel of row y (any rank's own rows).
  uint32_t column(int y, uint32_t i) const {
    return m_mode == Interleave::Scanline ? i : m_rowFirst[size_t(y)] + i * uint32_t(m_P);
  }
  // The local indices of row y's owned pixels: [rowBegin(y), rowBegin(y) + rowCount(y)).
  uint32_t rowBegin(int y) const { return m_rowBase[size_t(y)]; }
  uint32_t rowCount(int y) const { return m_rowCount[size_t(y)]; }
  // The global pixels of `rank` in its local order.
  static std::vector<uint32_t> pixelsOf(int width, int height, int ranks, int rank, Interleave mode);

 private:
  int m_W, m_H, m_P, m_rank;
  Interleave m_mode;
  std::vector<int> m_rowOwner;
  std::vector<uint32_t> m_rowShift, m_rowBase, m_rowFirst, m_rowCount;
  size_t m_owned = 0;
};

}  // namespace tetvr::render
