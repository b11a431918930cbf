// Merging a rank's own segments in step with the other ranks' (parallel runs).
//
// Cells are dealt round robin, so consecutive cells along a ray belong to
// different ranks. Merged as they come, a rank's own segments would each open
// a run that waits, cold in cache, for its neighbours' segments from another
// rank, and those arrive a send buffer later, or early when that rank runs
// ahead: per-pixel run lists grow to 8-16 and an insert costs twice a serial
// one. So every segment carries its cell's place in the frame's serial
// visiting order (RaySegment::order), own and arrived segments wait in two
// queues, and the queues are merged into the store in that order, as far as
// both sides have come: an own segment waits for an arrived one that follows
// it, an arrived one for this rank's scan conversion to pass its place. Each
// queue holds at most `capacity` segments; beyond that the oldest are merged
// anyway. The store is exact in any order: this changes the cost, never the
// image.
#pragma once
#include <cstdint>
#include <vector>

#include "render/segment_store.hpp"
#include "tetvr/types.hpp"

namespace tetvr::render {

class OrderedMerge {
 public:
  OrderedMerge(SegmentStore& store, size_t capacity) : m_store(store), m_own(capacity), m_arrived(capacity) {}
  // One of this rank's segments, in visiting order; s.pixel is the local pixel index.
  void own(const RaySegment& s) {
    while (m_own.full()) releaseOne();  // (in order: what precedes its oldest first)
    m_own.push(s);
  }
  // A segment from another rank, for local pixel `local`.
  void arrived(uint32_t local, const RaySegment& s) {
    while (m_arrived.full()) releaseOne();
    m_arrived.push(s).pixel = local;
  }
  // Merges what can go in order now: this rank's scan conversion has passed
  // every place below `frontier`. Then, while a queue holds more than `keep`,
  // its oldest (and what precedes them) are merged anyway.
  void release(uint32_t frontier, size_t keep) {
    while (!m_own.empty() && !m_arrived.empty()) releaseOne();
    while (!m_arrived.empty() && m_arrived.front().order < frontier) mergeFront(m_arrived);
    while (m_own.size() > keep || m_arrived.size() > keep) releaseOne();
  }
  // Merges everything still waiting, in order.
  void releaseAll() {
    while (!m_own.empty() && !m_arrived.empty()) releaseOne();
    drain(m_own);
    drain(m_arrived);
  }
  size_t waiting() const { return m_own.size() + m_arrived.size(); }
  // Drops anything still queued (a new frame; normally nothing is).
  void reset() {
    m_own.clear(), m_arrived.clear();
    m_mark = m_own.pushed();
  }
  size_t capacity() const { return m_own.capacity(); }
  // Own segments queued since the counter was last reset (when to poll).
  size_t added() const { return size_t(m_own.pushed() - m_mark); }
  void resetAdded() { m_mark = m_own.pushed(); }

 private:
  // A ring of segments, a power of two at least `capacity` long.
  class Ring {
   public:
    explicit Ring(size_t capacity) {
      size_t c = 64;
      while (c < capacity) c *= 2;
      m_buf.resize(c);
      m_mask = c - 1;
    }
    bool empty() const { return m_head == m_tail; }
    void clear() { m_head = m_tail; }
    bool full() const { return m_tail - m_head == m_buf.size(); }
    size_t size() const { return size_t(m_tail - m_head); }
    size_t capacity() const { return m_buf.size(); }
    uint64_t pushed() const { return m_tail; }
    RaySegment& push(const RaySegment& s) { return m_buf[m_tail++ & m_mask] = s; }
    const RaySegment& front() const { return m_buf[m_head & m_mask]; }
    const RaySegment& pop() { return m_buf[m_head++ & m_mask]; }

   private:
    std::vector<RaySegment> m_buf;
    uint64_t m_mask = 0, m_head = 0, m_tail = 0;
  };
  void mergeFront(Ring& q) {
    const RaySegment& s = q.pop();
    m_store.insert(s.pixel, s);
  }
  void drain(Ring& q) {
    while (!q.empty()) mergeFront(q);
  }
  // Merges the earlier of the two queue fronts (or the only one).
  void releaseOne() {
    mergeFront(m_arrived.empty() || (!m_own.empty() && m_own.front().order <= m_arrived.front().order) ? m_own : m_arrived);
  }
  SegmentStore& m_store;
  Ring m_own, m_arrived;
  uint64_t m_mark = 0;
};

}  // namespace tetvr::render
