#include "comm/segment_exchange.hpp"

#include <time.h>

#include <algorithm>
#include <stdexcept>
#include <cstdint>
#include <random>
#include <sched.h>
#include <sys/prctl.h>


namespace tetvr::comm {
namespace {

constexpr int kSegmentTag = 31;  // segment buffers of the current frame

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

  void post(size_t i, size_t capacity) { t->irecv(recvReq[i], recvBuf[i].data(), capacity, kSegmentTag); }
};

SegmentExchange::SegmentExchange(Transport& transport, const ExchangeOptions& o, Deliver deliver, Drain drain)
    : m_impl(new Impl), m_depth(o.depth), m_nbuf(o.buffers) {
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
  m_storage.resize(size_t(m.size) * size_t(m_nbuf) * size_t(m_depth));
  m_stream = reinterpret_cast<uintptr_t>(m_storage.data()) % 16 == 0;  // push() streams 16 bytes at a time
  m.sendReq.assign(size_t(m.size) * size_t(m_nbuf), Request{});
  size_t R = size_t(std::clamp(m.size, 4, 32));
  m.recvReq.assign(R, Request{});
  m.recvBuf.assign(R, std::vector<RaySegment>(size_t(m_depth)));
  m.indices.reserve(R);
  m.bytes.reserve(R);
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
  for (size_t i = 0; i < m.recvReq.size(); ++i) m.post(i, size_t(m_depth) * sizeof(RaySegment));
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
      size_t n = m.bytes[size_t(k)] / sizeof(RaySegment);
      if (m.tl) m.tl->to(Component::Merge);
      m.deliver(m.recvBuf[i].data(), n);
      if (m.tl) m.tl->to(Component::Recv);
      m_counters.segmentsReceived += n;
      ++m_counters.messagesReceived;
      m.post(i, size_t(m_depth) * sizeof(RaySegment));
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

void SegmentExchange::checkpoint() {
  Impl& m = *m_impl;
  stats::Scoped sync(m.tl, stats::Component::SyncWait);
  Request barrier;
  m.t->ibarrier(barrier);
  m.backoff.reset();
  while (true) {
    const bool progressed = pollAs(false) > 0;
    if (m.t->test(barrier)) break;
    if (progressed) m.backoff.reset();
    else m.backoff.idle();
  }
}

void SegmentExchange::sendCurrent(int dest) {
  Impl& m = *m_impl;
  Out& o = m_out[size_t(dest)];
  size_t idx = size_t(dest) * size_t(m_nbuf) + size_t(o.slot);
  using stats::Component;
  stats::Scoped scope(m.tl, Component::Send);
#if defined(__SSE2__)
  _mm_sfence();  // the streaming stores of push() are visible before the send
#endif
  m.t->issend(m.sendReq[idx], &m_storage[idx * size_t(m_depth)], o.n * sizeof(RaySegment), dest, kSegmentTag);
  ++m_counters.messagesSent;
  m_counters.segmentsSent += o.n;
  m_counters.bytesSent += uint64_t(o.n) * sizeof(RaySegment);
  o.n = 0;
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
    m.backoff.idle();
  }
}

void SegmentExchange::finish() {
  Impl& m = *m_impl;
  for (int d = 0; d < m.size; ++d)
    if (m_out[size_t(d)].n > 0) sendCurrent(d);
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
      const bool done = std::none_of(m.sendReq.begin(), m.sendReq.end(), [](const Request& r) { return r.active; });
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
    else m.backoff.idle();
  }
  stats::Scoped sync(m.tl, Component::SyncWait);
  // All messages of the frame are matched: cancel the idle receives and
  // deliver any that matched but had not been tested yet.
  for (size_t i = 0; i < m.recvReq.size(); ++i) {
    if (!m.recvReq[i].active) continue;
    size_t bytes = 0;
    if (m.t->cancelReceive(m.recvReq[i], &bytes)) {
      size_t n = bytes / sizeof(RaySegment);
      stats::Scoped merge(m.tl, Component::Merge);
      m.deliver(m.recvBuf[i].data(), n);
      m_counters.segmentsReceived += n;
      ++m_counters.messagesReceived;
    }
  }
}

}  // namespace tetvr::comm
