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
#include <algorithm>
#include <cstdint>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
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

// Each thread has its own store: cache-line aligned (and so padded) so that
// one store's counters, written on every insert, never share a line with
// another's fields (false sharing: docs/performance.md).
class alignas(64) SegmentStore {
 public:
  // `opaque`: a run with alpha >= opaque hides what lies behind it (1 disables).
  SegmentStore(size_t pixels, float opaque);
  // Empties the store for a new frame, keeping its memory (no page faults
  // and no zeroing of fresh pages in the frames that follow).
  void reset();
  void insert(uint32_t local, const RaySegment& s) { insert(local, s.zin, s.zout, s.r, s.g, s.b, s.a); }
  // Merges the segment into pixel `local`'s runs (inline: the hot path).
  [[gnu::always_inline]] inline void insert(uint32_t local, float zin, float zout, float r, float g, float b, float a);
  // Composites pixel `local` front to back into premultiplied RGBA (sorts its runs).
  void composite(uint32_t local, float out[4]);
  // composite(), the same bits, also finding the run in which the opacity
  // first reaches `threshold`: its depths and the opacity in front of it
  // (false, nothing set, if it never does).
  bool composite(uint32_t local, float out[4], float threshold, float& zin, float& zout, float& front);
  size_t runCount(uint32_t local) const { return m_heads[local].count; }
  const MergeCounters& counters() const { return m_counters; }
  // Segments whose runs are still held when compositing.
  uint64_t composited() const { return m_counters.runs; }

 private:
  struct Head {
    uint32_t offset = 0;     // the pixel's block in the pool
    uint16_t count = 0;      // runs held
    uint16_t cap = 0;        // block capacity: 0 or a power of two up to kMaxRuns
    float cutoff = 3.0e38f;  // anything starting at or behind this depth is hidden
  };
  static constexpr uint32_t kMaxRuns = 32768;
  // A pixel's block of capacity cap in the pool: zin[cap], zout[cap], then
  // premultiplied rgba[cap][4] (the depths the scan reads lie together).
  // Capacities are powers of two, so four floats from zin + j or zout + j,
  // j < cap a multiple of 4, always lie within the block.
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
    float* z = m_pool.data() + h.offset;
    return {z, z + h.cap, z + 2 * size_t(h.cap)};
  }
  void grow(Head& h);
  // Run `target` just became opaque: drop every run starting behind it.
  void cut(Head& h, Block k, int target);
  std::vector<Head> m_heads;
  std::vector<float> m_pool;
  std::vector<uint32_t> m_free[17];  // free blocks by log2 capacity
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

[[gnu::always_inline]] inline void SegmentStore::insert(uint32_t local, float zin, float zout, float r, float g, float b, float a) {
  Head& h = m_heads[local];
  ++m_counters.received;
  if (zin >= h.cutoff) {
    ++m_counters.dropped;
    return;
  }
  Block k = block(h);
  const int n = h.count;
  // The run this segment continues (it ends where the segment starts) and the
  // run that continues it (it starts where the segment ends): one pass over
  // the pixel's depths, no early exit.
  int pred = -1, succ = -1;
  int j = 0;
#if defined(__SSE2__)
  // Four depths per compare, the lanes past the last run masked off (a
  // block's depths can always be read four at a time: see Block): no loop
  // for the common short lists, long ones (many runs waiting for other
  // ranks' segments) stay cheap to search.
  const __m128 vin = _mm_set1_ps(zin), vout = _mm_set1_ps(zout);
  for (; j < n; j += 4) {
    const int live = n - j >= 4 ? 0xf : (1 << (n - j)) - 1;
    const int mp = _mm_movemask_ps(_mm_cmpeq_ps(_mm_loadu_ps(k.zout + j), vin)) & live;
    const int ms = _mm_movemask_ps(_mm_cmpeq_ps(_mm_loadu_ps(k.zin + j), vout)) & live;
    if (mp) pred = j + 31 - __builtin_clz(unsigned(mp));
    if (ms) succ = j + 31 - __builtin_clz(unsigned(ms));
  }
#else
  for (; j < n; ++j) {
    pred = k.zout[j] == zin ? j : pred;
    succ = k.zin[j] == zout ? j : succ;
  }
#endif
  int target;
  if (pred >= 0) {
    float* c = k.rgba + 4 * pred;
    overInto(c, r, g, b, a);
    k.zout[pred] = zout;
    ++m_counters.merges;
    target = pred;
    if (succ >= 0 && succ != pred) {  // the segment bridges two runs
      const float* q = k.rgba + 4 * succ;
      overInto(c, q[0], q[1], q[2], q[3]);
      k.zout[pred] = k.zout[succ];
      ++m_counters.merges;
      // Remove succ: the last run moves into its place.
      const int last = n - 1;
      if (pred == last) target = succ;
      k.move(last, succ);
      --h.count;
      --m_counters.runs;
    }
  } else if (succ >= 0) {
    // The segment lies in front of run succ: succ = segment over succ.
    float* c = k.rgba + 4 * succ;
    float s[4] = {r, g, b, a};
    overInto(s, c[0], c[1], c[2], c[3]);
    std::copy(s, s + 4, c);
    k.zin[succ] = zin;
    ++m_counters.merges;
    target = succ;
  } else {
    if (n == h.cap) {
      grow(h);
      k = block(h);
    }
    k.zin[n] = zin;
    k.zout[n] = zout;
    float* c = k.rgba + 4 * n;
    c[0] = r, c[1] = g, c[2] = b, c[3] = a;
    ++h.count;
    if (++m_counters.runs > m_counters.peakRuns) m_counters.peakRuns = m_counters.runs;
    target = n;
  }
  // (A run of no length, an opaque surface fragment alone, hides nothing
  // yet: the cut would drop the run itself. Segments have length.)
  if (k.rgba[4 * target + 3] >= m_opaque && k.zout[target] < h.cutoff && k.zin[target] < k.zout[target])
    cut(h, k, target);
}

}  // namespace tetvr::render
