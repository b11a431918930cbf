#include "comm/segment_exchange.hpp"

#include <mpi.h>
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <sched.h>
#include <sys/prctl.h>

#include "comm/communicator.hpp"
#include "comm/mpi_check.hpp"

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
  int rank = 0, size = 1;
  std::vector<MPI_Request> sendReq;
  std::vector<MPI_Request> recvReq;
  std::vector<std::vector<RaySegment>> recvBuf;
  std::vector<int> indices;
  std::vector<MPI_Status> statuses;
  Deliver deliver;
  Drain drain;
  double delayUs = 0;
  std::mt19937 rng;
  Backoff backoff;
  stats::Timeline* tl = nullptr;

  void delay() {
    if (delayUs <= 0) return;
    long ns = long(std::uniform_real_distribution<double>(0, delayUs)(rng) * 1000);
    timespec ts{0, ns};
    nanosleep(&ts, nullptr);
  }
  void post(size_t i, size_t bytes) {
    checkMpi(MPI_Irecv(recvBuf[i].data(), int(bytes), MPI_BYTE, MPI_ANY_SOURCE, kSegmentTag, MPI_COMM_WORLD, &recvReq[i]),
             "MPI_Irecv");
  }
};

SegmentExchange::SegmentExchange(Communicator& comm, const ExchangeOptions& o, Deliver deliver, Drain drain)
    : m_impl(new Impl), m_depth(o.depth), m_nbuf(o.buffers) {
  if (o.depth < 1) throw InputError("--buffer-depth must be at least 1");
  if (o.buffers < 1) throw InputError("--buffers must be at least 1");
  if (size_t(o.depth) * sizeof(RaySegment) > size_t(1) << 30) throw InputError("--buffer-depth is too large");
  Impl& m = *m_impl;
  m.rank = comm.rank();
  m.size = comm.size();
  m.deliver = std::move(deliver);
  m.drain = std::move(drain);
  m.delayUs = o.debugDelayUs;
  m.rng.seed(o.seed + unsigned(m.rank) * 7919u);
  prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);  // short sleeps mean short (default slack is 50 us)
  m_out.resize(size_t(m.size));
  m_storage.resize(size_t(m.size) * size_t(m_nbuf) * size_t(m_depth));
  m_stream = reinterpret_cast<uintptr_t>(m_storage.data()) % 16 == 0;  // push() streams 16 bytes at a time
  m.sendReq.assign(size_t(m.size) * size_t(m_nbuf), MPI_REQUEST_NULL);
  size_t R = size_t(std::clamp(m.size, 4, 32));
  m.recvReq.assign(R, MPI_REQUEST_NULL);
  m.recvBuf.assign(R, std::vector<RaySegment>(size_t(m_depth)));
  m.indices.resize(R);
  m.statuses.resize(R);
}

SegmentExchange::~SegmentExchange() {
  // A frame that threw midway: cancel what is still posted.
  for (auto& r : m_impl->recvReq)
    if (r != MPI_REQUEST_NULL) {
      MPI_Cancel(&r);
      MPI_Request_free(&r);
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
    int count = 0;
    checkMpi(MPI_Testsome(int(m.recvReq.size()), m.recvReq.data(), &count, m.indices.data(), m.statuses.data()),
             "MPI_Testsome");
    if (count <= 0) break;  // MPI_UNDEFINED when nothing is posted
    for (int k = 0; k < count; ++k) {
      size_t i = size_t(m.indices[size_t(k)]);
      int bytes = 0;
      MPI_Get_count(&m.statuses[size_t(k)], MPI_BYTE, &bytes);
      size_t n = size_t(bytes) / sizeof(RaySegment);
      m.delay();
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
  MPI_Request barrier = MPI_REQUEST_NULL;
  checkMpi(MPI_Ibarrier(MPI_COMM_WORLD, &barrier), "MPI_Ibarrier");
  m.backoff.reset();
  while (true) {
    const bool progressed = pollAs(false) > 0;
    int done = 0;
    checkMpi(MPI_Test(&barrier, &done, MPI_STATUS_IGNORE), "MPI_Test");
    if (done) break;
    if (progressed) m.backoff.reset();
    else m.backoff.idle();
  }
}

void SegmentExchange::sendCurrent(int dest) {
  Impl& m = *m_impl;
  Out& o = m_out[size_t(dest)];
  size_t idx = size_t(dest) * size_t(m_nbuf) + size_t(o.slot);
  m.delay();
  using stats::Component;
  stats::Scoped scope(m.tl, Component::Send);
#if defined(__SSE2__)
  _mm_sfence();  // the streaming stores of push() are visible before the send
#endif
  checkMpi(MPI_Issend(&m_storage[idx * size_t(m_depth)], int(o.n * sizeof(RaySegment)), MPI_BYTE, dest, kSegmentTag,
                      MPI_COMM_WORLD, &m.sendReq[idx]),
           "MPI_Issend");
  ++m_counters.messagesSent;
  m_counters.segmentsSent += o.n;
  m_counters.bytesSent += uint64_t(o.n) * sizeof(RaySegment);
  o.n = 0;
  o.slot = (o.slot + 1) % m_nbuf;
  size_t next = size_t(dest) * size_t(m_nbuf) + size_t(o.slot);
  if (m.sendReq[next] == MPI_REQUEST_NULL) return;
  int done = 0;
  checkMpi(MPI_Test(&m.sendReq[next], &done, MPI_STATUS_IGNORE), "MPI_Test");
  if (done) return;
  // Every buffer to `dest` is in flight: merge incoming work until one is free.
  ++m_counters.blockedSends;
  m.backoff.reset();
  stats::Scoped wait(m.tl, Component::SendWait);
  while (true) {
    if (pollAs(false) > 0) m.backoff.reset();
    checkMpi(MPI_Test(&m.sendReq[next], &done, MPI_STATUS_IGNORE), "MPI_Test");
    if (done) break;
    m.backoff.idle();
  }
}

void SegmentExchange::finish() {
  Impl& m = *m_impl;
  for (int d = 0; d < m.size; ++d)
    if (m_out[size_t(d)].n > 0) sendCurrent(d);
  using stats::Component;
  MPI_Request barrier = MPI_REQUEST_NULL;
  bool inBarrier = false;
  m.backoff.reset();
  // Waiting for segments (recv_wait) until this rank joins the consensus, then
  // for the others (sync_wait); merging what arrives meanwhile (poll()).
  stats::Scoped waiting(m.tl, Component::RecvWait);
  while (true) {
    bool progressed = pollAs(false) > 0;
    int done = 0;
    if (!inBarrier) {
      checkMpi(MPI_Testall(int(m.sendReq.size()), m.sendReq.data(), &done, MPI_STATUSES_IGNORE), "MPI_Testall");
      if (done) {
        // Every message this rank sent has been matched: join the consensus.
        if (m.tl) m.tl->to(Component::SyncWait);
        checkMpi(MPI_Ibarrier(MPI_COMM_WORLD, &barrier), "MPI_Ibarrier");
        inBarrier = true;
        progressed = true;
      }
    } else {
      checkMpi(MPI_Test(&barrier, &done, MPI_STATUS_IGNORE), "MPI_Test");
      if (done) break;
    }
    if (progressed) m.backoff.reset();
    else m.backoff.idle();
  }
  stats::Scoped sync(m.tl, Component::SyncWait);
  // All messages of the frame are matched: cancel the idle receives and
  // deliver any that matched but had not been tested yet.
  for (size_t i = 0; i < m.recvReq.size(); ++i) {
    if (m.recvReq[i] == MPI_REQUEST_NULL) continue;
    checkMpi(MPI_Cancel(&m.recvReq[i]), "MPI_Cancel");
    MPI_Status st;
    checkMpi(MPI_Wait(&m.recvReq[i], &st), "MPI_Wait");
    int cancelled = 0;
    MPI_Test_cancelled(&st, &cancelled);
    if (!cancelled) {
      int bytes = 0;
      MPI_Get_count(&st, MPI_BYTE, &bytes);
      size_t n = size_t(bytes) / sizeof(RaySegment);
      stats::Scoped merge(m.tl, Component::Merge);
      m.deliver(m.recvBuf[i].data(), n);
      m_counters.segmentsReceived += n;
      ++m_counters.messagesReceived;
    }
  }
}

}  // namespace tetvr::comm
