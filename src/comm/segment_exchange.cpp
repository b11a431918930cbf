#include "comm/segment_exchange.hpp"

#include <time.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <cstdint>
#include <random>
#include <sched.h>
#include <sys/prctl.h>


namespace tetvr::comm {
namespace {

constexpr int kSegmentTag = 31;  // segment buffers of the current frame

// The trailer that ends every message: the sender in `pixel`, its frontier
// in `order`, the message's number from that sender to this destination in
// the bits of `zin` (messages match receives in order, but the receives
// complete, and are tested, in any order: the receiver delivers each
// sender's messages by number).
RaySegment trailer(int source, uint32_t frontier, uint32_t seq) {
  RaySegment t{};
  t.pixel = uint32_t(source);
  t.order = frontier;
  std::memcpy(&t.zin, &seq, sizeof seq);
  return t;
}
uint32_t trailerSeq(const RaySegment& t) {
  uint32_t seq;
  std::memcpy(&seq, &t.zin, sizeof seq);
  return seq;
}

// Waiting without burning a core: yields first (they cost nothing when no
// other process wants the core, and hand it over when ranks are
// oversubscribed), then sleeps that grow to 100 us.
class Backoff {
 public:
  void reset() { m_idle = 0; }
  void idle() {
    if (++m_idle < 32) {
      sched_yield();
      return;
    }
    long us = std::min(100L, 2L << std::min(6, (m_idle - 32) / 8));
    timespec ts{0, us * 1000};
    nanosleep(&ts, nullptr);
  }

 private:
  int m_idle = 0;
};

}  // namespace

struct SegmentExchange::Impl {
  Transport* t = nullptr;
  int rank = 0, size = 1;
  std::vector<Request> sendReq;
  std::vector<Request> recvReq;
  std::vector<std::vector<RaySegment>> recvBuf;
  std::vector<int> indices;
  std::vector<size_t> bytes;
  Deliver deliver;
  Drain drain;
  Backoff backoff;
  stats::Timeline* tl = nullptr;

  void post(size_t i) { t->irecv(recvReq[i], recvBuf[i].data(), recvBuf[i].size() * sizeof(RaySegment), kSegmentTag); }
  // Per source: the next message number to deliver, and the buffers that
  // arrived ahead of it (buffer index, bytes), not re-posted until delivered.
  std::vector<uint32_t> expected;
  std::vector<std::vector<std::pair<size_t, size_t>>> ahead;
  std::vector<uint32_t> sent;  // per destination: messages sent this frame
  // Per destination: the frontier-only message (a trailer alone) in flight.
  std::vector<RaySegment> notes;
  std::vector<Request> noteReq;

  // Receive buffer i completed with `length` bytes: delivers it and any of
  // its sender's that waited for it, in order, re-posting each buffer
  // delivered if `repost`. Returns the segments and messages delivered.
  std::pair<size_t, size_t> arrived(size_t i, size_t length, bool repost) {
    const size_t records = length / sizeof(RaySegment);
    if (records < 1 || length % sizeof(RaySegment) != 0 || recvBuf[i][records - 1].pixel >= uint32_t(size))
      throw std::logic_error("segment exchange: a message without its trailer (" + std::to_string(length) + " bytes)");
    const int source = int(recvBuf[i][records - 1].pixel);
    auto& wait = ahead[size_t(source)];
    wait.emplace_back(i, length);
    std::pair<size_t, size_t> done{0, 0};
    for (bool found = true; found;) {
      found = false;
      for (size_t k = 0; k < wait.size(); ++k) {
        const auto [b, got] = wait[k];
        const RaySegment& tail = recvBuf[b][got / sizeof(RaySegment) - 1];
        if (trailerSeq(tail) != expected[size_t(source)]) continue;
        const size_t n = got / sizeof(RaySegment) - 1;
        deliver(source, recvBuf[b].data(), n, tail.order);
        ++expected[size_t(source)];
        done.first += n, ++done.second;
        wait.erase(wait.begin() + long(k));
        if (repost) post(b);
        found = true;
        break;
      }
    }
    return done;
  }
};

SegmentExchange::SegmentExchange(Transport& transport, const ExchangeOptions& o, Deliver deliver, Drain drain)
    : m_impl(new Impl), m_depth(o.depth), m_nbuf(o.buffers), m_slot(o.depth + 1) {
  // (RenderOptions::validate() has checked the user's settings.)
  if (o.depth < 1 || o.buffers < 1 || size_t(o.depth) * sizeof(RaySegment) > size_t(1) << 30)
    throw std::logic_error("SegmentExchange: buffer depth or count out of range");
  Impl& m = *m_impl;
  m.t = &transport;
  m.rank = transport.rank();
  m.size = transport.size();
  m.deliver = std::move(deliver);
  m.drain = std::move(drain);
  prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);  // short sleeps mean short (default slack is 50 us)
  m_out.resize(size_t(m.size));
  m_storage.resize(size_t(m.size) * size_t(m_nbuf) * size_t(m_slot));
  m_stream = reinterpret_cast<uintptr_t>(m_storage.data()) % 16 == 0;  // push() streams 16 bytes at a time
  m.sendReq.assign(size_t(m.size) * size_t(m_nbuf), Request{});
  size_t R = size_t(std::clamp(m.size, 4, 32));
  m.recvReq.assign(R, Request{});
  m.recvBuf.assign(R, std::vector<RaySegment>(size_t(m_slot)));
  m.indices.reserve(R);
  m.bytes.reserve(R);
  m.expected.assign(size_t(m.size), 0);
  m.ahead.assign(size_t(m.size), {});
  m.sent.assign(size_t(m.size), 0);
  m.notes.assign(size_t(m.size), RaySegment{});
  m.noteReq.assign(size_t(m.size), Request{});
}

SegmentExchange::~SegmentExchange() {
  // A frame that threw midway: cancel what is still posted.
  for (auto& r : m_impl->recvReq)
    if (r.active) try {
        m_impl->t->cancelReceive(r, nullptr);
      } catch (...) {
      }
}

void SegmentExchange::beginFrame(stats::Timeline* timeline) {
  Impl& m = *m_impl;
  m.tl = timeline;
  m_counters = {};
  for (auto& o : m_out) o = {};
  std::fill(m.expected.begin(), m.expected.end(), 0);
  std::fill(m.sent.begin(), m.sent.end(), 0);
  for (auto& a : m.ahead) a.clear();
  for (size_t i = 0; i < m.recvReq.size(); ++i) m.post(i);
}

size_t SegmentExchange::pollAs(bool chargePoll) {
  Impl& m = *m_impl;
  size_t total = 0;
  using stats::Component;
  const Component home = chargePoll || !m.tl ? Component::Poll : m.tl->current();
  stats::Scoped scope(m.tl, home);
  while (true) {
    m.indices.clear();
    m.bytes.clear();
    const int count = m.t->testSome(m.recvReq, m.indices, m.bytes);
    if (count <= 0) break;
    for (int k = 0; k < count; ++k) {
      size_t i = size_t(m.indices[size_t(k)]);
      if (m.tl) m.tl->to(Component::Merge);
      const auto [n, messages] = m.arrived(i, m.bytes[size_t(k)], true);
      if (m.tl) m.tl->to(Component::Recv);
      m_counters.segmentsReceived += n;
      m_counters.messagesReceived += messages;
      if (m.tl) m.tl->to(home);
    }
    total += size_t(count);
  }
  if (total && !chargePoll && m.drain) {
    if (m.tl) m.tl->to(Component::Merge);
    m.drain();
    if (m.tl) m.tl->to(home);
  }
  return total;
}

void SegmentExchange::idle() {
  if (m_cancel && m_cancel->load(std::memory_order_relaxed)) throw Cancelled();
  m_impl->backoff.idle();
}

void SegmentExchange::checkpoint(uint32_t frontier) {
  Impl& m = *m_impl;
  for (int d = 0; d < m.size; ++d) {
    if (d != m.rank && m_out[size_t(d)].quiet) sendNote(d, frontier);
    m_out[size_t(d)].quiet = true;
  }
  stats::Scoped sync(m.tl, stats::Component::SyncWait);
  Request barrier;
  m.t->ibarrier(barrier);
  m.backoff.reset();
  while (true) {
    const bool progressed = pollAs(false) > 0;
    if (m.t->test(barrier)) break;
    if (progressed) m.backoff.reset();
    else idle();
  }
}

void SegmentExchange::sendNote(int dest, uint32_t frontier) {
  Impl& m = *m_impl;
  Out& o = m_out[size_t(dest)];
  Request& r = m.noteReq[size_t(dest)];
  if (r.active && !m.t->test(r)) return;  // the last note is still in flight: skip this one
  // What waits in the partial buffer still has to come: bound by its first segment.
  const size_t idx = size_t(dest) * size_t(m_nbuf) + size_t(o.slot);
  const uint32_t f = o.n > 0 ? std::min(frontier, m_storage[idx * size_t(m_slot)].order) : frontier;
  stats::Scoped scope(m.tl, stats::Component::Send);
  m.notes[size_t(dest)] = trailer(m.rank, f, m.sent[size_t(dest)]++);
  m.t->issend(r, &m.notes[size_t(dest)], sizeof(RaySegment), dest, kSegmentTag);
  ++m_counters.notesSent;
}

void SegmentExchange::sendCurrent(int dest, uint32_t frontier) {
  Impl& m = *m_impl;
  Out& o = m_out[size_t(dest)];
  size_t idx = size_t(dest) * size_t(m_nbuf) + size_t(o.slot);
  RaySegment* buffer = &m_storage[idx * size_t(m_slot)];
  buffer[o.n] = trailer(m.rank, frontier, m.sent[size_t(dest)]++);
  using stats::Component;
  stats::Scoped scope(m.tl, Component::Send);
#if defined(__SSE2__)
  _mm_sfence();  // the streaming stores of push() are visible before the send
#endif
  m.t->issend(m.sendReq[idx], buffer, (o.n + 1) * sizeof(RaySegment), dest, kSegmentTag);
  ++m_counters.messagesSent;
  m_counters.segmentsSent += o.n;
  m_counters.bytesSent += uint64_t(o.n) * sizeof(RaySegment);
  o.n = 0;
  o.quiet = false;
  o.slot = (o.slot + 1) % m_nbuf;
  size_t next = size_t(dest) * size_t(m_nbuf) + size_t(o.slot);
  if (m.t->test(m.sendReq[next])) return;
  // Every buffer to `dest` is in flight: merge incoming work until one is free.
  ++m_counters.blockedSends;
  m.backoff.reset();
  stats::Scoped wait(m.tl, Component::SendWait);
  while (true) {
    if (pollAs(false) > 0) m.backoff.reset();
    if (m.t->test(m.sendReq[next])) break;
    idle();
  }
}

void SegmentExchange::finish() {
  Impl& m = *m_impl;
  for (int d = 0; d < m.size; ++d)
    if (m_out[size_t(d)].n > 0) sendCurrent(d, UINT32_MAX);
  using stats::Component;
  Request barrier;
  bool inBarrier = false;
  m.backoff.reset();
  // Waiting for segments (recv_wait) until this rank joins the consensus, then
  // for the others (sync_wait); merging what arrives meanwhile (poll()).
  stats::Scoped waiting(m.tl, Component::RecvWait);
  while (true) {
    bool progressed = pollAs(false) > 0;
    if (!inBarrier) {
      // One progress call for all sends (as MPI_Testall), not one per request.
      m.indices.clear();
      m.bytes.clear();
      m.t->testSome(m.sendReq, m.indices, m.bytes);
      m.t->testSome(m.noteReq, m.indices, m.bytes);
      auto idle = [](const std::vector<Request>& q) {
        return std::none_of(q.begin(), q.end(), [](const Request& r) { return r.active; });
      };
      const bool done = idle(m.sendReq) && idle(m.noteReq);
      if (done) {
        // Every message this rank sent has been matched: join the consensus.
        if (m.tl) m.tl->to(Component::SyncWait);
        m.t->ibarrier(barrier);
        inBarrier = true;
        progressed = true;
      }
    } else {
      if (m.t->test(barrier)) break;
    }
    if (progressed) m.backoff.reset();
    else idle();
  }
  stats::Scoped sync(m.tl, Component::SyncWait);
  // All messages of the frame are matched: cancel the idle receives and
  // deliver any that matched but had not been tested yet.
  for (size_t i = 0; i < m.recvReq.size(); ++i) {
    if (!m.recvReq[i].active) continue;
    size_t bytes = 0;
    if (m.t->cancelReceive(m.recvReq[i], &bytes)) {
      stats::Scoped merge(m.tl, Component::Merge);
      const auto [n, messages] = m.arrived(i, bytes, false);
      m_counters.segmentsReceived += n;
      m_counters.messagesReceived += messages;
    }
  }
  for (int r = 0; r < m.size; ++r)
    if (!m.ahead[size_t(r)].empty())
      throw std::logic_error("segment exchange: rank " + std::to_string(r) + "'s message " +
                             std::to_string(m.expected[size_t(r)]) + " never arrived");
}

}  // namespace tetvr::comm
