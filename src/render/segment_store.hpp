// Per-pixel run lists for the pixels a rank owns. Segments arrive in any order
// (a rank's own segments at once, other ranks' later, in batches); each pixel
// keeps its runs unordered in a small block. A segment that meets a run
// exactly (exit depth == entry depth, bit for bit) is merged with the over
// operator, found by one scan of the pixel's runs: no sorting, no shifting,
// so the cost does not depend on the arrival order. A run that becomes opaque
// discards everything behind it (early termination). What remains is sorted
// and composited front to back at the end; gaps between runs (non-convex
// meshes) simply composite in order.
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "tetvr/types.hpp"

namespace tetvr::render {

struct MergeCounters {
  uint64_t received = 0;   // segments inserted
  uint64_t merges = 0;     // over operations (segment into run, or run into run)
  uint64_t dropped = 0;    // segments or runs discarded behind an opaque run
  uint64_t runs = 0;       // runs held now
  uint64_t peakRuns = 0;   // the most runs held at once
};

class SegmentStore {
 public:
  // `opaque`: a run with alpha >= opaque hides what lies behind it (1 disables).
  SegmentStore(size_t pixels, float opaque);
  void insert(uint32_t local, const RaySegment& s) { insert(local, s.zin, s.zout, s.r, s.g, s.b, s.a); }
  // Merges the segment into pixel `local`'s runs.
  void insert(uint32_t local, float zin, float zout, float r, float g, float b, float a);
  // Composites pixel `local` front to back into premultiplied RGBA (sorts its runs).
  void composite(uint32_t local, float out[4]);
  size_t runCount(uint32_t local) const { return m_heads[local].count; }
  const MergeCounters& counters() const { return m_counters; }
  // Segments whose runs are still held when compositing.
  uint64_t composited() const { return m_counters.runs; }

 private:
  struct Head {
    uint32_t offset = 0;
    uint16_t count = 0;
    uint8_t capLog2 = 0;  // capacity 2^capLog2 - 1 ... 0 means no block
    uint8_t pad = 0;
    float cutoff = 3.0e38f;  // anything starting at or behind this depth is hidden
  };
  // A pixel's block of capacity cap in the pool: zin[cap], zout[cap], then
  // premultiplied rgba[cap][4] (the depths the scan reads lie together).
  static constexpr size_t kFloatsPerRun = 6;
  struct Block {
    float *zin, *zout, *rgba;
    void move(int from, int to) {
      zin[to] = zin[from], zout[to] = zout[from];
      for (int c = 0; c < 4; ++c) rgba[4 * to + c] = rgba[4 * from + c];
    }
    void swap(int i, int j) {
      std::swap(zin[i], zin[j]), std::swap(zout[i], zout[j]);
      for (int c = 0; c < 4; ++c) std::swap(rgba[4 * i + c], rgba[4 * j + c]);
    }
  };
  Block block(const Head& h) {
    const size_t cap = h.capLog2 ? size_t(1) << (h.capLog2 - 1) : 0;
    float* z = m_pool.data() + h.offset;
    return {z, z + cap, z + 2 * cap};
  }
  void grow(Head& h);
  std::vector<Head> m_heads;
  std::vector<float> m_pool;
  std::vector<uint32_t> m_free[24];
  float m_opaque;
  MergeCounters m_counters;
};

// front = front over (r, g, b, a), premultiplied.
inline void overInto(float* front, float r, float g, float b, float a) {
  float t = 1.0f - front[3];
  front[0] += t * r;
  front[1] += t * g;
  front[2] += t * b;
  front[3] += t * a;
}

}  // namespace tetvr::render
