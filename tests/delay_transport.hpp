// A test decorator over any Transport: random delays before each send and
// after each completed receive, so the exchange's orderings get shaken up
// (replaces the library's old test-only option).
#pragma once
#include <time.h>

#include <random>

#include "tetvr/transport.hpp"

namespace tetvr::test {

class DelayTransport final : public Transport {
 public:
  DelayTransport(Transport& inner, double maxUs, unsigned seed) : m_t(inner), m_maxUs(maxUs), m_rng(seed + 7919u * unsigned(inner.rank())) {}
  int rank() const override { return m_t.rank(); }
  int size() const override { return m_t.size(); }
  double wtime() const override { return m_t.wtime(); }
  void allreduce(std::span<double> v, ReduceOp op) override { m_t.allreduce(v, op); }
  void allreduce(std::span<uint64_t> v, ReduceOp op) override { m_t.allreduce(v, op); }
  void broadcast(std::span<std::byte> d, int root) override { m_t.broadcast(d, root); }
  std::vector<std::byte> gatherBytes(std::span<const std::byte> l, int root, std::vector<size_t>* s) override {
    return m_t.gatherBytes(l, root, s);
  }
  std::vector<std::byte> allToAll(const std::vector<std::vector<std::byte>>& o, std::vector<size_t>* s) override {
    return m_t.allToAll(o, s);
  }
  void barrier() override { m_t.barrier(); }
  void issend(Request& r, const void* d, size_t n, int dest, int tag) override {
    delay();
    m_t.issend(r, d, n, dest, tag);
  }
  void irecv(Request& r, void* d, size_t cap, int tag) override { m_t.irecv(r, d, cap, tag); }
  void ibarrier(Request& r) override { m_t.ibarrier(r); }
  bool test(Request& r, size_t* bytes) override { return m_t.test(r, bytes); }
  int testSome(std::span<Request> reqs, std::vector<int>& idx, std::vector<size_t>& bytes) override {
    int n = m_t.testSome(reqs, idx, bytes);
    for (int i = 0; i < n; ++i) delay();
    return n;
  }
  bool cancelReceive(Request& r, size_t* bytes) override { return m_t.cancelReceive(r, bytes); }
  void send(const void* d, size_t n, int dest, int tag) override { m_t.send(d, n, dest, tag); }
  void recv(void* d, size_t n, int src, int tag) override { m_t.recv(d, n, src, tag); }
  bool concurrent() const override { return m_t.concurrent(); }
  // A delayed duplicate of the inner transport's duplicate (one per renderer thread).
  std::unique_ptr<Transport> duplicate() override {
    auto d = std::make_unique<DelayTransport>(m_owned.emplace_back(m_t.duplicate()).operator*(), m_maxUs, ++m_dups);
    return d;
  }

 private:
  void delay() {
    if (m_maxUs <= 0) return;
    timespec ts{0, long(std::uniform_real_distribution<double>(0, m_maxUs)(m_rng) * 1000)};
    nanosleep(&ts, nullptr);
  }
  Transport& m_t;
  double m_maxUs;
  std::mt19937 m_rng;
  std::vector<std::unique_ptr<Transport>> m_owned;  // the inner duplicates
  unsigned m_dups = 0;
};

}  // namespace tetvr::test
