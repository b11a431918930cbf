#include "render/image_partition.hpp"

#include <cmath>

#include "tetvr/types.hpp"

namespace tetvr {

Interleave parseInterleave(const std::string& s) {
  if (s == "scanline") return Interleave::Scanline;
  if (s == "pixel") return Interleave::Pixel;
  throw InputError("interleave '" + s + "': expected scanline or pixel");
}
const char* interleaveName(Interleave i) { return i == Interleave::Scanline ? "scanline" : "pixel"; }

}  // namespace tetvr

namespace tetvr::render {

ImagePartition::ImagePartition(int W, int H, int P, int rank, Interleave mode, const RowBands& rows)
    : m_W(W), m_H(H), m_P(P), m_rank(rank), m_mode(mode) {
  m_rowOwner.resize(size_t(H));
  m_rowShift.resize(size_t(H));
  m_rowBase.resize(size_t(H));
  m_rowFirst.resize(size_t(H));
  m_rowCount.resize(size_t(H));
  uint32_t q = uint32_t(std::max(1.0, std::floor(std::sqrt(double(P)))));
  size_t base = 0;
  for (int y = 0; y < H; ++y) {
    m_rowOwner[size_t(y)] = y % P;
    // owner(x, y) = (x + shift) mod P with shift = (y q) mod P
    uint32_t shift = uint32_t((uint64_t(y) * q) % uint64_t(P));
    m_rowShift[size_t(y)] = shift;
    m_rowBase[size_t(y)] = uint32_t(base);
    size_t n = 0;
    if (mode == Interleave::Scanline) {
      if (y % P == rank) n = size_t(W);
    } else {
      uint32_t first = (uint32_t(rank) + uint32_t(P) - shift) % uint32_t(P);  // smallest x with owner == rank
      m_rowFirst[size_t(y)] = first;
      if (first < uint32_t(W)) n = (uint32_t(W) - 1 - first) / uint32_t(P) + 1;
    }
    if (!rows.owns(y)) n = 0;
    m_rowCount[size_t(y)] = uint32_t(n);
    base += n;
  }
  m_owned = base;
}

std::vector<uint32_t> ImagePartition::pixelsOf(int W, int H, int P, int rank, Interleave mode) {
  ImagePartition part(W, H, P, rank, mode);
  std::vector<uint32_t> px(part.ownedCount());
  for (uint32_t y = 0; y < uint32_t(H); ++y)
    for (uint32_t x = 0; x < uint32_t(W); ++x)
      if (part.owner(x, y) == rank) px[part.local(x, y)] = y * uint32_t(W) + x;
  return px;
}

}  // namespace tetvr::render
