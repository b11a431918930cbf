// Per-pixel run lists for the pixels a rank owns. Segments arrive in any order;
// each pixel keeps its runs sorted by entry depth. A segment that meets a run
// exactly (exit depth == entry depth, bit for bit) is merged with the over
// operator; a run that becomes opaque discards everything behind it (early
// termination). What remains is composited front to back at the end; gaps
// between runs (non-convex meshes) simply composite in order.
#pragma once
#include <cstdint>
#include <vector>

#include "tetvr/types.hpp"

namespace tetvr::render {

struct Run {
  float zin, zout;
  float r, g, b, a;
};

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
  void insert(uint32_t local, float zin, float zout, float r, float g, float b, float a);
  // Composites pixel `local` front to back into premultiplied RGBA.
  void composite(uint32_t local, float out[4]) const;
  size_t runCount(uint32_t local) const { return m_heads[local].count; }
  const Run* runs(uint32_t local) const { return m_pool.data() + m_heads[local].offset; }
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
  void grow(Head& h);
  std::vector<Head> m_heads;
  std::vector<Run> m_pool;
  std::vector<uint32_t> m_free[24];
  float m_opaque;
  MergeCounters m_counters;
};

inline void over(Run& front, float r, float g, float b, float a) {
  float t = 1.0f - front.a;
  front.r += t * r;
  front.g += t * g;
  front.b += t * b;
  front.a += t * a;
}

}  // namespace tetvr::render
