#include "render/segment_store.hpp"

#include <algorithm>
#include <cstring>

namespace tetvr::render {

SegmentStore::SegmentStore(size_t pixels, float opaque) : m_heads(pixels), m_opaque(opaque) {
  m_pool.reserve(pixels * 2 * kFloatsPerRun);
}

void SegmentStore::grow(Head& h) {
  const uint8_t cls = uint8_t(h.capLog2 + 1);
  const uint32_t cap = 1u << (cls - 1), oldCap = h.capLog2 ? 1u << (h.capLog2 - 1) : 0u;
  uint32_t off;
  if (!m_free[cls].empty()) {
    off = m_free[cls].back();
    m_free[cls].pop_back();
  } else {
    off = uint32_t(m_pool.size());
    m_pool.resize(m_pool.size() + size_t(cap) * kFloatsPerRun);
  }
  if (h.count) {
    const float* src = m_pool.data() + h.offset;
    float* dst = m_pool.data() + off;
    std::memcpy(dst, src, sizeof(float) * h.count);                              // zin
    std::memcpy(dst + cap, src + oldCap, sizeof(float) * h.count);               // zout
    std::memcpy(dst + 2 * cap, src + 2 * oldCap, sizeof(float) * 4 * h.count);   // rgba
  }
  if (h.capLog2) m_free[h.capLog2].push_back(h.offset);
  h.offset = off;
  h.capLog2 = cls;
}

void SegmentStore::insert(uint32_t local, float zin, float zout, float r, float g, float b, float a) {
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
  for (int j = 0; j < n; ++j) {
    pred = k.zout[j] == zin ? j : pred;
    succ = k.zin[j] == zout ? j : succ;
  }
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
    float t = 1.0f - a;
    c[0] = r + t * c[0];
    c[1] = g + t * c[1];
    c[2] = b + t * c[2];
    c[3] = a + t * c[3];
    k.zin[succ] = zin;
    ++m_counters.merges;
    target = succ;
  } else {
    if (h.count + 1u > (h.capLog2 ? (1u << (h.capLog2 - 1)) : 0u)) {
      grow(h);
      k = block(h);
    }
    k.zin[n] = zin;
    k.zout[n] = zout;
    float* c = k.rgba + 4 * n;
    c[0] = r, c[1] = g, c[2] = b, c[3] = a;
    ++h.count;
    ++m_counters.runs;
    m_counters.peakRuns = std::max(m_counters.peakRuns, m_counters.runs);
    target = n;
  }
  if (k.rgba[4 * target + 3] >= m_opaque && k.zout[target] < h.cutoff) {
    // An opaque run hides every run that starts at or behind its exit.
    h.cutoff = k.zout[target];
    int j = 0;
    while (j < h.count) {
      if (k.zin[j] >= h.cutoff) {
        k.move(h.count - 1, j);
        --h.count;
        --m_counters.runs;
        ++m_counters.dropped;
      } else {
        ++j;
      }
    }
  }
  if (h.count == 0xffff) throw std::runtime_error("more than 65535 unmerged runs on one pixel");
}

void SegmentStore::composite(uint32_t local, float out[4]) {
  const Head& h = m_heads[local];
  Block k = block(h);
  // Runs are kept unordered; the few left at the end are sorted by entry.
  for (int i = 1; i < h.count; ++i)
    for (int j = i; j > 0 && k.zin[j - 1] > k.zin[j]; --j) k.swap(j - 1, j);
  float C[4] = {0, 0, 0, 0};
  for (int i = 0; i < h.count; ++i) {
    const float* c = k.rgba + 4 * i;
    float t = 1.0f - C[3];
    C[0] += t * c[0];
    C[1] += t * c[1];
    C[2] += t * c[2];
    C[3] += t * c[3];
  }
  std::memcpy(out, C, sizeof C);
}

}  // namespace tetvr::render
