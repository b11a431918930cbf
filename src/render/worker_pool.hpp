// A fork-join pool for the threads of one rank. The calling thread is thread
// 0; the others wait, blocked (no spinning: oversubscribed runs stay fast),
// until run() hands them the next task.
#pragma once
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace tetvr::render {

class WorkerPool {
 public:
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  int size() const { return m_size; }
  // Runs f(t) for every t in [0, size()) at once, t = 0 on the calling
  // thread; returns when all have returned and rethrows the first exception
  // (by thread index) any of them threw.
  void run(const std::function<void(int)>& f);

 private:
  void work(int t);
  int m_size;
  std::vector<std::thread> m_threads;
  std::mutex m_mu;
  std::condition_variable m_start, m_done;
  const std::function<void(int)>* m_task = nullptr;
  uint64_t m_generation = 0;
  int m_running = 0;
  bool m_stop = false;
  std::vector<std::exception_ptr> m_errors;
};

}  // namespace tetvr::render
