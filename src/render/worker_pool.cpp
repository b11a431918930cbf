#include "render/worker_pool.hpp"

namespace tetvr::render {

WorkerPool::WorkerPool(int threads) : m_size(threads < 1 ? 1 : threads), m_errors(size_t(m_size)) {
  for (int t = 1; t < m_size; ++t) m_threads.emplace_back([this, t] { work(t); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lk(m_mu);
    m_stop = true;
  }
  m_start.notify_all();
  for (auto& t : m_threads) t.join();
}

void WorkerPool::work(int t) {
  uint64_t seen = 0;
  while (true) {
    const std::function<void(int)>* task;
    {
      std::unique_lock lk(m_mu);
      m_start.wait(lk, [&] { return m_stop || m_generation != seen; });
      if (m_stop) return;
      seen = m_generation;
      task = m_task;
    }
    std::exception_ptr error;
    try {
      (*task)(t);
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard lk(m_mu);
    m_errors[size_t(t)] = error;
    if (--m_running == 0) m_done.notify_all();
  }
}

void WorkerPool::run(const std::function<void(int)>& f) {
  if (m_size == 1) {
    f(0);
    return;
  }
  {
    std::lock_guard lk(m_mu);
    m_task = &f;
    m_running = m_size - 1;
    for (auto& e : m_errors) e = nullptr;
    ++m_generation;
  }
  m_start.notify_all();
  try {
    f(0);
  } catch (...) {
    m_errors[0] = std::current_exception();
  }
  std::unique_lock lk(m_mu);
  m_done.wait(lk, [&] { return m_running == 0; });
  m_task = nullptr;
  for (auto& e : m_errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace tetvr::render
