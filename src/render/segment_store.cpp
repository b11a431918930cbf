#include "render/segment_store.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace tetvr::render {

SegmentStore::SegmentStore(size_t pixels, float opaque) : m_heads(pixels), m_opaque(opaque) {
  m_pool.reserve(pixels * 2 * kFloatsPerRun);
}

void SegmentStore::reset() {
  std::fill(m_heads.begin(), m_heads.end(), Head{});
  m_pool.clear();
  for (auto& f : m_free) f.clear();
  m_counters = {};
}

void SegmentStore::grow(Head& h) {
  const uint32_t oldCap = h.cap, cap = oldCap ? 2 * oldCap : 1;
  if (cap > kMaxRuns) throw std::runtime_error("more than " + std::to_string(kMaxRuns) + " unmerged runs on one pixel");
  const int cls = __builtin_ctz(cap);
  uint32_t off;
  if (!m_free[cls].empty()) {
    off = m_free[cls].back();
    m_free[cls].pop_back();
  } else {
    if (m_pool.size() + size_t(cap) * kFloatsPerRun > UINT32_MAX)
      throw std::runtime_error("segment store: more than 2^32 floats of unmerged runs on one rank");
    off = uint32_t(m_pool.size());
    m_pool.resize(m_pool.size() + size_t(cap) * kFloatsPerRun);
  }
  if (h.count) {
    const float* src = m_pool.data() + h.offset;
    float* dst = m_pool.data() + off;
    std::memcpy(dst, src, sizeof(float) * h.count);                             // zin
    std::memcpy(dst + cap, src + oldCap, sizeof(float) * h.count);              // zout
    std::memcpy(dst + 2 * cap, src + 2 * oldCap, sizeof(float) * 4 * h.count);  // rgba
  }
  if (oldCap) m_free[__builtin_ctz(oldCap)].push_back(h.offset);
  h.offset = off;
  h.cap = uint16_t(cap);
}

void SegmentStore::cut(Head& h, Block k, int target) {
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

bool SegmentStore::composite(uint32_t local, float out[4], float threshold, float& zin, float& zout, float& front) {
  composite(local, out);  // (sorts the runs)
  const Head& h = m_heads[local];
  Block k = block(h);
  float A = 0;
  for (int i = 0; i < h.count; ++i) {
    const float next = A + (1.0f - A) * k.rgba[4 * i + 3];
    if (next >= threshold) {
      zin = k.zin[i], zout = k.zout[i], front = A;
      return true;
    }
    A = next;
  }
  return false;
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
