// The asynchronous, double-buffered segment exchange of section 6 of the
// paper. Segments for another rank's pixels go into that destination's
// current buffer of `depth` segments; a full buffer is sent with a
// non-blocking synchronous send while scan conversion fills its companion
// (`buffers` per destination). poll() merges whatever has arrived in the
// pre-posted receives. When every buffer to a destination is still in flight,
// the rank keeps receiving and merging until one completes: that is what makes
// the scheme deadlock-free (every rank always drains its input).
//
// Every message ends with one trailer record: the sender's rank and its
// frontier, a bound below every segment it will still send to this
// destination (segments travel in visiting order and messages never overtake
// each other). The receiver merges each pixel's segments in the frame's
// visiting order as far as all the frontiers allow (render/ordered_merge.hpp),
// so the image is the one-process image bit for bit. A destination that got
// no message since the previous checkpoint is sent a note at the next (a
// trailer alone: the segment buffers and so the message counts stay as the
// scale model predicts), so no frontier lags more than two checkpoints.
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
#include <atomic>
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
  uint64_t notesSent = 0;     // frontier-only messages to quiet destinations (not in messagesSent)
};

class SegmentExchange {
 public:
  // The segments of one arrived buffer from `source`, and its frontier: every
  // segment `source` sends later has order >= frontier (UINT32_MAX: none).
  using Deliver = std::function<void(int source, const RaySegment*, size_t, uint32_t frontier)>;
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
  // Appends a segment for rank `dest` (never this rank); a rank's segments to
  // one destination come in visiting order (non-decreasing s.order).
  void push(int dest, const RaySegment& s) {
    Out& o = m_out[size_t(dest)];
    RaySegment* d = &m_storage[(size_t(dest) * size_t(m_nbuf) + size_t(o.slot)) * size_t(m_slot) + o.n];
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
    if (++o.n == uint32_t(m_depth)) sendCurrent(dest, s.order);
  }
  // Merges every buffer that has arrived; returns how many. The test is
  // charged to t_poll, or, inside a wait, to that wait.
  size_t poll() { return pollAs(true); }
  // No cells left: flush, merge until the whole exchange is complete.
  void finish();
  // Every rank calls this at the same points of a frame: it merges what
  // arrives until all ranks have reached the point (a non-blocking barrier),
  // which bounds how far the ranks drift apart. `frontier`: every segment
  // this rank pushes after the checkpoint has order >= frontier.
  void checkpoint(uint32_t frontier);
  const ExchangeCounters& counters() const { return m_counters; }
  int depth() const { return m_depth; }
  // Every wait throws Cancelled once *flag is true (null: never).
  void setCancelFlag(const std::atomic<bool>* flag) { m_cancel = flag; }

 private:
  struct Out {
    uint32_t n = 0;
    int slot = 0;
    bool quiet = true;  // nothing sent to this destination since the last checkpoint
  };
  void sendCurrent(int dest, uint32_t frontier);
  void sendNote(int dest, uint32_t frontier);
  size_t pollAs(bool chargePoll);
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  std::vector<Out> m_out;
  std::vector<RaySegment> m_storage;
  int m_depth, m_nbuf;
  int m_slot;  // records per buffer: m_depth segments and the trailer
  bool m_stream = false;  // the send buffers are 16-byte aligned (streaming stores)
  const std::atomic<bool>* m_cancel = nullptr;
  void idle();  // one back-off step of a wait (checks the cancel flag)
  ExchangeCounters m_counters;
};

}  // namespace tetvr::comm
