#include "render/segment_store.hpp"

#include <algorithm>
#include <cstring>

namespace tetvr::render {

SegmentStore::SegmentStore(size_t pixels, float opaque) : m_heads(pixels), m_opaque(opaque) {
  m_pool.reserve(pixels * 2);
}

void SegmentStore::grow(Head& h) {
  uint8_t cls = uint8_t(h.capLog2 + 1);
  uint32_t cap = 1u << (cls - 1);
  uint32_t off;
  if (!m_free[cls].empty()) {
    off = m_free[cls].back();
    m_free[cls].pop_back();
  } else {
    off = uint32_t(m_pool.size());
    m_pool.resize(m_pool.size() + cap);
  }
  if (h.count) std::memcpy(&m_pool[off], &m_pool[h.offset], sizeof(Run) * h.count);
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
  Run* runs = m_pool.data() + h.offset;
  int n = h.count;
  // Insertion point: after every run that starts at or before zin. Segments
  // mostly arrive behind what is there (front-to-back regions): scan from the back.
  int i = n;
  if (n > 8 && runs[n - 1].zin > zin) {
    // A late segment (from another rank, or out of order) belongs further to
    // the front of a long list: binary search instead of a long scan.
    int lo = 0, hi = n;  // first run with zin > zin
    while (lo < hi) {
      int mid = (lo + hi) / 2;
      if (runs[mid].zin > zin) hi = mid;
      else lo = mid + 1;
    }
    i = lo;
  } else {
    while (i > 0 && runs[i - 1].zin > zin) --i;
  }
  int target;
  if (i > 0 && runs[i - 1].zout == zin) {
    Run& p = runs[i - 1];
    over(p, r, g, b, a);
    p.zout = zout;
    ++m_counters.merges;
    if (i < n && runs[i].zin == zout) {  // the segment bridged two runs
      over(p, runs[i].r, runs[i].g, runs[i].b, runs[i].a);
      p.zout = runs[i].zout;
      std::memmove(runs + i, runs + i + 1, sizeof(Run) * size_t(n - i - 1));
      --h.count;
      --m_counters.runs;
      ++m_counters.merges;
    }
    target = i - 1;
  } else if (i < n && runs[i].zin == zout) {
    Run& q = runs[i];
    Run s{zin, q.zout, r, g, b, a};
    over(s, q.r, q.g, q.b, q.a);
    q = s;
    ++m_counters.merges;
    target = i;
  } else {
    if (h.count + 1u > (h.capLog2 ? (1u << (h.capLog2 - 1)) : 0u)) {
      grow(h);
      runs = m_pool.data() + h.offset;
    }
    std::memmove(runs + i + 1, runs + i, sizeof(Run) * size_t(n - i));
    runs[i] = Run{zin, zout, r, g, b, a};
    ++h.count;
    ++m_counters.runs;
    m_counters.peakRuns = std::max(m_counters.peakRuns, m_counters.runs);
    target = i;
  }
  const Run& t = runs[target];
  if (t.a >= m_opaque && t.zout < h.cutoff) {
    h.cutoff = t.zout;
    int keep = target + 1;
    while (keep < h.count && runs[keep].zin < h.cutoff) ++keep;
    int gone = h.count - keep;
    if (gone > 0) {
      // Runs are sorted by entry: those from `keep` on start behind the opaque run.
      h.count = uint16_t(keep);
      m_counters.runs -= uint64_t(gone);
      m_counters.dropped += uint64_t(gone);
    }
  }
  if (h.count == 0xffff) throw std::runtime_error("more than 65535 unmerged runs on one pixel");
}

void SegmentStore::composite(uint32_t local, float out[4]) const {
  const Head& h = m_heads[local];
  const Run* runs = m_pool.data() + h.offset;
  float C[4] = {0, 0, 0, 0};
  for (int i = 0; i < h.count; ++i) {
    float t = 1.0f - C[3];
    C[0] += t * runs[i].r;
    C[1] += t * runs[i].g;
    C[2] += t * runs[i].b;
    C[3] += t * runs[i].a;
  }
  std::memcpy(out, C, sizeof C);
}

}  // namespace tetvr::render
