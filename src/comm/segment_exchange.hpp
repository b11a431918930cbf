// The asynchronous, double-buffered segment exchange of section 6 of the
// paper. Segments for another rank's pixels go into that destination's
// current buffer of `depth` segments; a full buffer is sent with a
// non-blocking synchronous send while scan conversion fills its companion
// (`buffers` per destination). poll() merges whatever has arrived in the
// pre-posted receives. When every buffer to a destination is still in flight,
// the rank keeps receiving and merging until one completes: that is what makes
// the scheme deadlock-free (every rank always drains its input).
//
// Termination (Hoefler, Siebert and Lumsdaine's non-blocking consensus): once
// a rank has no cells left it flushes its partial buffers and keeps merging;
// when all its synchronous sends have been matched it enters a non-blocking
// barrier; when the barrier completes every message of the frame has been
// matched, and the remaining posted receives are cancelled (delivering any
// that had matched). Waits back off with short sleeps instead of spinning, so
// oversubscribed runs stay fast.
//
// The exchange talks to the other ranks only through a Transport.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "stats/timeline.hpp"
#include "tetvr/transport.hpp"
#include "tetvr/types.hpp"

namespace tetvr::comm {

struct ExchangeOptions {
  int depth = 400;  // segments per buffer
  int buffers = 2;  // buffers per destination
};

struct ExchangeCounters {
  uint64_t segmentsSent = 0, segmentsReceived = 0;
  uint64_t messagesSent = 0, messagesReceived = 0, bytesSent = 0;
  uint64_t blockedSends = 0;  // times every buffer to a destination was in flight
};

class SegmentExchange {
 public:
  using Deliver = std::function<void(const RaySegment*, size_t)>;
  using Drain = std::function<void()>;
  // `deliver` takes the segments of each arrived buffer; `drain` (optional)
  // is called inside the waits after buffers arrived, to merge what can be
  // merged meanwhile (charged to t_merge).
  SegmentExchange(Transport& transport, const ExchangeOptions& options, Deliver deliver, Drain drain = {});
  ~SegmentExchange();
  SegmentExchange(const SegmentExchange&) = delete;
  SegmentExchange& operator=(const SegmentExchange&) = delete;

  // Starts a frame: posts the receives, resets the counters. Time spent in the
  // exchange is charged to `timeline` (poll, send, recv, the waits; delivered
  // segments are merged under t_merge).
  void beginFrame(stats::Timeline* timeline);
  // Appends a segment for rank `dest` (never this rank).
  void push(int dest, const RaySegment& s) {
    Out& o = m_out[size_t(dest)];
    RaySegment* d = &m_storage[(size_t(dest) * size_t(m_nbuf) + size_t(o.slot)) * size_t(m_depth) + o.n];
#if defined(__SSE2__)
    // Streaming stores: the buffer was last read by the receiving core (the
    // transfer is a single copy by the receiver), so plain stores would first
    // fetch its lines back. (Oxygen Post, 2 ranks: 0.009-0.019 -> 0.005 s of
    // copying per frame.) The segment is read through __m128i loads, which
    // may alias anything; the buffer's 32-byte slots are 16-byte aligned
    // (checked once: m_stream).
    static_assert(sizeof(RaySegment) == 32);
    if (!m_stream) {
      *d = s;
    } else {
      const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(&s));
      const __m128i hi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(&s) + 1);
      _mm_stream_si128(reinterpret_cast<__m128i*>(d), lo);
      _mm_stream_si128(reinterpret_cast<__m128i*>(d) + 1, hi);
    }
#else
    *d = s;
#endif
    if (++o.n == uint32_t(m_depth)) sendCurrent(dest);
  }
  // Merges every buffer that has arrived; returns how many. The test is
  // charged to t_poll, or, inside a wait, to that wait.
  size_t poll() { return pollAs(true); }
  // No cells left: flush, merge until the whole exchange is complete.
  void finish();
  // Every rank calls this at the same points of a frame: it merges what
  // arrives until all ranks have reached the point (a non-blocking barrier),
  // which bounds how far the ranks drift apart.
  void checkpoint();
  const ExchangeCounters& counters() const { return m_counters; }
  int depth() const { return m_depth; }

 private:
  struct Out {
    uint32_t n = 0;
    int slot = 0;
  };
  void sendCurrent(int dest);
  size_t pollAs(bool chargePoll);
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  std::vector<Out> m_out;
  std::vector<RaySegment> m_storage;
  int m_depth, m_nbuf;
  bool m_stream = false;  // the send buffers are 16-byte aligned (streaming stores)
  ExchangeCounters m_counters;
};

}  // namespace tetvr::comm
