// The in-process transport. One mutex guards the whole group (it is for
// tests: correctness and MPI's semantics, not speed). Collectives are built
// from point-to-point messages on a reserved tag, linear in P.
#include "comm/local_transport.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <unordered_set>

namespace tetvr::comm {

namespace {
constexpr int kCollectiveTag = 99;

struct Op {
  enum Kind { Send, Recv, Barrier } kind;
  int peer = -1;    // send: destination; receive: the source wanted (-1: any)
  int source = -1;  // send: this rank; receive: the actual source, once matched
  int tag = 0;
  const void* sdata = nullptr;
  void* rdata = nullptr;
  size_t bytes = 0;  // send: size; receive: capacity, then the size received
  uint64_t generation = 0;
  bool done = false;
};
}  // namespace

struct LocalGroup::State {
  explicit State(int n) : size(n), sends(size_t(n)), recvs(size_t(n)), barrierCalls(size_t(n), 0) {}
  int size;
  std::mutex mu;
  std::condition_variable cv;
  bool aborted = false;
  // Unmatched sends by destination, unmatched receives by receiver, in posting order.
  std::vector<std::deque<Op*>> sends, recvs;
  std::vector<uint64_t> barrierCalls;
  std::map<uint64_t, int> barrierArrivals;
  std::unordered_set<Op*> live;  // every operation not yet completed and tested (the lock is held)
  // Duplicates (Transport::duplicate), the k-th made by each rank's k-th call.
  std::vector<std::shared_ptr<State>> children;
  std::vector<size_t> duplicates = std::vector<size_t>(size_t(size), 0);

  // Ends this group and its duplicates.
  void abort() {
    std::vector<std::shared_ptr<State>> kids;
    {
      std::lock_guard lk(mu);
      aborted = true;
      cv.notify_all();
      kids = children;
    }
    for (auto& k : kids) k->abort();
  }
  ~State() {
    // Operations never completed (a rank failed, or a request was dropped).
    for (Op* o : live) delete o;
  }

  Op* track(Op* op) {
    live.insert(op);
    return op;
  }
  void release(Op* op) {
    live.erase(op);
    delete op;
  }

  void checkAbort() const {
    if (aborted) throw std::runtime_error("in-process transport: another rank failed");
  }
  static bool matches(const Op& recv, int source, int tag) {
    return recv.tag == tag && (recv.peer < 0 || recv.peer == source);
  }
  // Delivers send `s` from `source` into receive `r` (the lock is held).
  void complete(Op& s, int source, Op& r) {
    if (s.bytes > r.bytes)
      throw std::runtime_error("in-process transport: a message of " + std::to_string(s.bytes) +
                               " bytes for a receive of " + std::to_string(r.bytes));
    if (s.bytes) std::memcpy(r.rdata, s.sdata, s.bytes);
    r.bytes = s.bytes;
    r.source = source;
    s.done = r.done = true;
    cv.notify_all();
  }
};

namespace {

class LocalTransport final : public Transport {
 public:
  LocalTransport(std::shared_ptr<LocalGroup::State> st, int rank) : m_st(std::move(st)), m_rank(rank) {}
  int rank() const override { return m_rank; }
  int size() const override { return m_st->size; }
  double wtime() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }

  void allreduce(std::span<double> v, ReduceOp op) override { reduce(v, op); }
  void allreduce(std::span<uint64_t> v, ReduceOp op) override { reduce(v, op); }
  void broadcast(std::span<std::byte> data, int root) override {
    if (m_rank == root) {
      for (int r = 0; r < size(); ++r)
        if (r != root) send(data.data(), data.size(), r, kCollectiveTag);
    } else {
      recv(data.data(), data.size(), root, kCollectiveTag);
    }
  }
  std::vector<std::byte> gatherBytes(std::span<const std::byte> local, int root, std::vector<size_t>* sizes) override {
    uint64_t n = local.size();
    if (m_rank != root) {
      send(&n, sizeof n, root, kCollectiveTag);
      send(local.data(), local.size(), root, kCollectiveTag);
      return {};
    }
    std::vector<std::byte> all;
    if (sizes) sizes->assign(size_t(size()), 0);
    for (int r = 0; r < size(); ++r) {
      uint64_t k = n;
      if (r != root) recv(&k, sizeof k, r, kCollectiveTag);
      const size_t at = all.size();
      all.resize(at + k);
      if (r == root) std::copy(local.begin(), local.end(), all.begin() + long(at));
      else recv(all.data() + at, k, r, kCollectiveTag);
      if (sizes) (*sizes)[size_t(r)] = k;
    }
    return all;
  }
  std::vector<std::byte> allToAll(const std::vector<std::vector<std::byte>>& out, std::vector<size_t>* sizes) override {
    if (out.size() != size_t(size())) throw std::logic_error("allToAll: one buffer per rank expected");
    // Everything posted before anything is waited for: no ordering deadlock.
    std::vector<Request> sends(static_cast<size_t>(size()));
    std::vector<uint64_t> counts(static_cast<size_t>(size()));
    std::vector<Request> cr(static_cast<size_t>(size()));
    for (int d = 0; d < size(); ++d) counts[size_t(d)] = out[size_t(d)].size();
    std::vector<uint64_t> in(static_cast<size_t>(size()));
    for (int s = 0; s < size(); ++s) postRecv(cr[size_t(s)], &in[size_t(s)], sizeof(uint64_t), s, kCollectiveTag);
    std::vector<Request> cs(static_cast<size_t>(size()));
    for (int d = 0; d < size(); ++d) issend(cs[size_t(d)], &counts[size_t(d)], sizeof(uint64_t), d, kCollectiveTag);
    for (auto& r : cr) wait(r);
    for (auto& r : cs) wait(r);
    size_t total = 0;
    std::vector<size_t> at(static_cast<size_t>(size()));
    for (int s = 0; s < size(); ++s) at[size_t(s)] = total, total += in[size_t(s)];
    std::vector<std::byte> all(total);
    for (int s = 0; s < size(); ++s) postRecv(cr[size_t(s)], all.data() + at[size_t(s)], in[size_t(s)], s, kCollectiveTag);
    for (int d = 0; d < size(); ++d) issend(sends[size_t(d)], out[size_t(d)].data(), out[size_t(d)].size(), d, kCollectiveTag);
    for (auto& r : cr) wait(r);
    for (auto& r : sends) wait(r);
    if (sizes) sizes->assign(in.begin(), in.end());
    return all;
  }
  void barrier() override {
    Request r;
    ibarrier(r);
    wait(r);
  }

  void issend(Request& req, const void* data, size_t bytes, int dest, int tag) override {
    if (dest < 0 || dest >= size()) throw std::logic_error("in-process transport: no rank " + std::to_string(dest));
    std::lock_guard lk(m_st->mu);
    m_st->checkAbort();
    auto* s = m_st->track(new Op{Op::Send, dest, m_rank, tag, data, nullptr, bytes});
    auto& q = m_st->recvs[size_t(dest)];
    // The oldest matching receive. (No earlier send of this rank can match
    // it: it would have matched when the receive was posted. So messages from
    // one rank to another never overtake.)
    auto it = std::find_if(q.begin(), q.end(), [&](Op* r) { return LocalGroup::State::matches(*r, m_rank, tag); });
    if (it != q.end()) {
      Op* r = *it;
      q.erase(it);
      m_st->complete(*s, m_rank, *r);
    } else {
      m_st->sends[size_t(dest)].push_back(s);
    }
    req = {reinterpret_cast<uint64_t>(s), true};
  }
  void irecv(Request& req, void* data, size_t capacity, int tag) override { postRecv(req, data, capacity, -1, tag); }
  void ibarrier(Request& req) override {
    std::lock_guard lk(m_st->mu);
    m_st->checkAbort();
    const uint64_t gen = m_st->barrierCalls[size_t(m_rank)]++;
    ++m_st->barrierArrivals[gen];
    m_st->cv.notify_all();
    req = {reinterpret_cast<uint64_t>(m_st->track(new Op{Op::Barrier, -1, m_rank, 0, nullptr, nullptr, 0, gen})), true};
  }
  bool test(Request& req, size_t* bytes) override {
    if (bytes) *bytes = 0;
    if (!req.active) return true;
    std::lock_guard lk(m_st->mu);
    m_st->checkAbort();
    return testLocked(req, bytes);
  }
  int testSome(std::span<Request> reqs, std::vector<int>& indices, std::vector<size_t>& bytes) override {
    std::lock_guard lk(m_st->mu);
    m_st->checkAbort();
    int n = 0;
    for (size_t i = 0; i < reqs.size(); ++i) {
      if (!reqs[i].active) continue;
      size_t b = 0;
      if (testLocked(reqs[i], &b)) {
        indices.push_back(int(i));
        bytes.push_back(b);
        ++n;
      }
    }
    return n;
  }
  bool cancelReceive(Request& req, size_t* bytes) override {
    if (bytes) *bytes = 0;
    if (!req.active) return false;
    std::lock_guard lk(m_st->mu);
    Op* op = reinterpret_cast<Op*>(req.handle);
    req.active = false;
    if (op->done) {
      if (bytes) *bytes = op->bytes;
      m_st->release(op);
      return true;
    }
    auto& q = m_st->recvs[size_t(m_rank)];
    q.erase(std::remove(q.begin(), q.end(), op), q.end());
    m_st->release(op);
    return false;
  }
  void send(const void* data, size_t bytes, int dest, int tag) override {
    Request r;
    issend(r, data, bytes, dest, tag);
    wait(r);
  }
  bool concurrent() const override { return true; }
  std::unique_ptr<Transport> duplicate() override {
    std::lock_guard lk(m_st->mu);
    m_st->checkAbort();
    const size_t k = m_st->duplicates[size_t(m_rank)]++;
    if (k == m_st->children.size()) m_st->children.push_back(std::make_shared<LocalGroup::State>(m_st->size));
    return std::make_unique<LocalTransport>(m_st->children[k], m_rank);
  }
  void recv(void* data, size_t bytes, int source, int tag) override {
    Request r;
    postRecv(r, data, bytes, source, tag);
    size_t got = 0;
    wait(r, &got);
    if (got != bytes)
      throw std::runtime_error("in-process transport: expected " + std::to_string(bytes) + " bytes, got " +
                               std::to_string(got));
  }

 private:
  template <class T>
  void reduce(std::span<T> v, ReduceOp op) {
    auto all = gatherBytes(std::as_bytes(v), 0, nullptr);
    if (m_rank == 0) {
      std::vector<T> in(all.size() / sizeof(T));
      std::memcpy(in.data(), all.data(), all.size());
      for (size_t r = 1; r < size_t(size()); ++r)
        for (size_t i = 0; i < v.size(); ++i) {
          T x = in[r * v.size() + i];
          v[i] = op == ReduceOp::Sum ? v[i] + x : op == ReduceOp::Min ? std::min(v[i], x) : std::max(v[i], x);
        }
    }
    broadcast(std::as_writable_bytes(v), 0);
  }
  void postRecv(Request& req, void* data, size_t capacity, int source, int tag) {
    std::lock_guard lk(m_st->mu);
    m_st->checkAbort();
    auto* r = m_st->track(new Op{Op::Recv, source, -1, tag, nullptr, data, capacity});
    req = {reinterpret_cast<uint64_t>(r), true};
    // The oldest matching send from any (or the named) source.
    auto& q = m_st->sends[size_t(m_rank)];
    for (auto it = q.begin(); it != q.end(); ++it) {
      Op* s = *it;
      if (LocalGroup::State::matches(*r, s->source, s->tag)) {
        q.erase(it);
        m_st->complete(*s, s->source, *r);
        return;
      }
    }
    m_st->recvs[size_t(m_rank)].push_back(r);
  }
  bool testLocked(Request& req, size_t* bytes) {
    Op* op = reinterpret_cast<Op*>(req.handle);
    bool done = op->done;
    if (op->kind == Op::Barrier) done = m_st->barrierArrivals[op->generation] == size();
    if (!done) return false;
    if (bytes && op->kind == Op::Recv) *bytes = op->bytes;
    m_st->release(op);
    req.active = false;
    return true;
  }
  void wait(Request& req, size_t* bytes = nullptr) {
    std::unique_lock lk(m_st->mu);
    while (true) {
      m_st->checkAbort();
      if (testLocked(req, bytes)) return;
      m_st->cv.wait_for(lk, std::chrono::milliseconds(50));
    }
  }

  std::shared_ptr<LocalGroup::State> m_st;
  int m_rank;
};

}  // namespace

LocalGroup::LocalGroup(int size) : m_state(std::make_shared<State>(size)) {
  if (size < 1) throw std::invalid_argument("LocalGroup: size must be at least 1");
}
LocalGroup::~LocalGroup() = default;
int LocalGroup::size() const { return m_state->size; }
std::unique_ptr<Transport> LocalGroup::transport(int rank) {
  if (rank < 0 || rank >= m_state->size) throw std::invalid_argument("LocalGroup: no rank " + std::to_string(rank));
  return std::make_unique<LocalTransport>(m_state, rank);
}
void LocalGroup::abort() { m_state->abort(); }

void LocalGroup::run(int size, const std::function<void(Transport&)>& f) {
  LocalGroup group(size);
  std::vector<std::exception_ptr> errors(static_cast<size_t>(size));
  std::vector<std::thread> threads;
  for (int r = 0; r < size; ++r)
    threads.emplace_back([&, r] {
      try {
        auto t = group.transport(r);
        f(*t);
      } catch (...) {
        errors[size_t(r)] = std::current_exception();
        group.abort();
      }
    });
  for (auto& t : threads) t.join();
  // The first rank that failed for a reason of its own (not the abort).
  std::exception_ptr first;
  for (auto& e : errors) {
    if (!e) continue;
    try {
      std::rethrow_exception(e);
    } catch (const std::runtime_error& x) {
      if (std::string(x.what()).find("another rank failed") != std::string::npos) {
        if (!first) first = e;
        continue;
      }
      std::rethrow_exception(e);
    } catch (...) {
      std::rethrow_exception(e);
    }
  }
  if (first) std::rethrow_exception(first);
}

}  // namespace tetvr::comm
