// Merging a rank's own segments and the other ranks' in the frame's visiting
// order (parallel runs), so that each pixel receives its segments in exactly
// the order one process gives them and the image is the one-process image
// bit for bit.
//
// Every segment carries its cell's place in the frame's serial visiting order
// (RaySegment::order). Each rank's segments form a stream in that order: this
// rank's own as it scan-converts, every other rank's as its buffers arrive
// (a source sends in visiting order and messages never overtake). Each stream
// also has a frontier: every segment it will still bring has order >=
// frontier (this rank's scan position; a source's trailer, see
// comm/segment_exchange.hpp). A queued segment is merged once no stream can
// bring an earlier one: a k-way merge over the streams' lower bounds (the
// front's order, or the frontier of an empty stream) kept in a binary heap,
// so the cost per merged run is O(log P). Cells are dealt round robin, so
// merged in order, a ray's segments continue one run instead of opening runs
// that wait, cold in cache, for their neighbours (which cost twice a serial
// insert when merged as they came).
//
// Queues grow as needed and never merge out of order; how much waits is
// bounded by how far the ranks drift apart (the checkpoints, and the
// exchange's sends to quiet destinations at each checkpoint).
#pragma once
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "render/segment_store.hpp"
#include "tetvr/types.hpp"

namespace tetvr::render {

// A segment waiting in the merge: as a RaySegment, but for this rank's pixel
// `local` (an index into its store) instead of the packed image position.
struct QueuedSegment {
  uint32_t local;
  float zin, zout;
  float r, g, b, a;
  uint32_t order;
};

class OrderedMerge {
 public:
  // `streams` ranks, this one `self`; each queue starts with room for `capacity`.
  OrderedMerge(SegmentStore& store, int streams, int self, size_t capacity)
      : m_store(store), m_self(self), m_streams(size_t(streams), Stream(capacity)) {
    reset();
  }
  // One of this rank's segments (visiting order).
  void own(const QueuedSegment& s) { push(m_self, s); }
  // A segment from rank `source`, for local pixel `local`.
  void arrived(int source, uint32_t local, const RaySegment& s) {
    push(source, {local, s.zin, s.zout, s.r, s.g, s.b, s.a, s.order});
  }
  // Every segment `stream` brings from now on has order >= frontier.
  void advance(int stream, uint32_t frontier) {
    Stream& q = m_streams[size_t(stream)];
    if (frontier < q.frontier)
      throw std::logic_error("ordered merge: stream " + std::to_string(stream) + "'s frontier went back");
    q.frontier = frontier;
    if (q.empty()) raise(stream);
  }
  // Merges, in visiting order, every queued segment no stream can precede.
  void release() {
    while (true) {
      const int m = m_heap[0];
      Stream& q = m_streams[size_t(m)];
      if (q.empty()) return;  // the lowest bound is a frontier: wait for that stream
      const uint32_t bound = secondKey();
      // (Orders are never equal across streams: a cell lies on one rank.)
      while (!q.empty() && q.front().order <= bound) {
        const QueuedSegment& s = q.pop();
        m_store.insert(s.local, s.zin, s.zout, s.r, s.g, s.b, s.a);
        --m_waiting;
      }
      raise(m);
    }
  }
  // Every stream is complete (the exchange has finished): merges the rest, in order.
  void releaseAll() {
    for (size_t i = 0; i < m_streams.size(); ++i) advance(int(i), UINT32_MAX);
    release();
    for (auto& q : m_streams)
      if (!q.empty()) throw std::logic_error("ordered merge: segments left after the frame");
  }
  size_t waiting() const { return m_waiting; }
  // A new frame: empty queues, frontiers at zero (keeps the memory).
  void reset() {
    for (auto& q : m_streams) q.clear(), q.frontier = q.last = 0;
    m_waiting = 0;
    m_heap.resize(m_streams.size());
    m_pos.resize(m_streams.size());
    for (size_t i = 0; i < m_streams.size(); ++i) m_heap[i] = int(i), m_pos[i] = i;
    m_mark = m_pushedOwn = 0;
  }
  // Own segments queued since the counter was last reset (when to poll).
  size_t added() const { return size_t(m_pushedOwn - m_mark); }
  void resetAdded() { m_mark = m_pushedOwn; }

 private:
  // A growable ring of one stream's segments, and the stream's frontier.
  class Stream {
   public:
    explicit Stream(size_t capacity) {
      size_t c = 64;
      while (c < capacity) c *= 2;
      m_buf.resize(c);
      m_mask = c - 1;
    }
    bool empty() const { return m_head == m_tail; }
    void clear() { m_head = m_tail = 0; }
    size_t size() const { return size_t(m_tail - m_head); }
    QueuedSegment& push(const QueuedSegment& s) {
      if (size() == m_buf.size()) grow();
      return m_buf[m_tail++ & m_mask] = s;
    }
    const QueuedSegment& front() const { return m_buf[m_head & m_mask]; }
    const QueuedSegment& pop() { return m_buf[m_head++ & m_mask]; }
    uint32_t frontier = 0;
    uint32_t last = 0;  // the order of the latest segment pushed

   private:
    void grow() {
      std::vector<QueuedSegment> b(2 * m_buf.size());
      for (uint64_t i = m_head; i < m_tail; ++i) b[i - m_head] = m_buf[i & m_mask];
      m_tail -= m_head, m_head = 0;
      m_buf.swap(b);
      m_mask = m_buf.size() - 1;
    }
    std::vector<QueuedSegment> m_buf;
    uint64_t m_mask = 0, m_head = 0, m_tail = 0;
  };

  QueuedSegment& push(int stream, const QueuedSegment& s) {
    Stream& q = m_streams[size_t(stream)];
    if (s.order < q.frontier || s.order < q.last)
      throw std::logic_error("ordered merge: stream " + std::to_string(stream) + " is out of visiting order");
    q.last = s.order;
    const bool wasEmpty = q.empty();
    QueuedSegment& r = q.push(s);
    ++m_waiting;
    if (stream == m_self) ++m_pushedOwn;
    if (wasEmpty) raise(stream);
    return r;
  }
  // The stream's lower bound on what it still brings.
  uint32_t key(int stream) const {
    const Stream& q = m_streams[size_t(stream)];
    return q.empty() ? q.frontier : q.front().order;
  }
  uint32_t secondKey() const {
    uint32_t k = UINT32_MAX;
    if (m_heap.size() > 1) k = key(m_heap[1]);
    if (m_heap.size() > 2) k = std::min(k, key(m_heap[2]));
    return k;
  }
  // Stream `s`'s key grew (keys only grow): sift it down.
  void raise(int s) {
    size_t i = m_pos[size_t(s)];
    const uint32_t k = key(s);
    const size_t n = m_heap.size();
    while (true) {
      size_t c = 2 * i + 1;
      if (c >= n) break;
      if (c + 1 < n && key(m_heap[c + 1]) < key(m_heap[c])) ++c;
      if (key(m_heap[c]) >= k) break;
      m_heap[i] = m_heap[c];
      m_pos[size_t(m_heap[i])] = i;
      i = c;
    }
    m_heap[i] = s;
    m_pos[size_t(s)] = i;
  }

  SegmentStore& m_store;
  int m_self;
  std::vector<Stream> m_streams;
  std::vector<int> m_heap;     // streams as a min-heap by key
  std::vector<size_t> m_pos;   // each stream's place in the heap
  size_t m_waiting = 0;
  uint64_t m_pushedOwn = 0, m_mark = 0;
};

}  // namespace tetvr::render
