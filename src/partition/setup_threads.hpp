// The set-up's work on a rank's threads (assembly, canonical ordering,
// orientation, the k-d tree). Work is cut into fixed chunks whose results
// depend only on the chunk, and combined in chunk order, so the result is
// the same, bit for bit, for any thread count; which thread runs a chunk
// only changes the time.
#pragma once
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace tetvr::partition {

// The set-up's threads. Unlike a fork-join pool, the caller works through
// the chunks itself and returns when every chunk is done, without waiting
// for threads that never took one: on a loaded machine a thread that wakes
// late finds nothing left and costs nothing (a set-up makes a few hundred
// such calls; waiting for every thread each time cost seconds at 10M cells).
class SetupPool {
 public:
  explicit SetupPool(int threads);
  ~SetupPool();
  SetupPool(const SetupPool&) = delete;
  SetupPool& operator=(const SetupPool&) = delete;
  int size() const { return int(m_threads.size()) + 1; }
  // f(c) for every chunk c in [0, k), on the caller and the threads; the
  // exception of the lowest chunk that threw, if any, is rethrown.
  void run(size_t k, const std::function<void(size_t)>& f);

 private:
  struct Task {
    size_t k = 0;
    const std::function<void(size_t)>* f = nullptr;
    std::atomic<size_t> next{0}, done{0};
    std::mutex mu;
    std::condition_variable finished;
    size_t errorChunk = SIZE_MAX;
    std::exception_ptr error;
  };
  static void work(Task& t);
  std::vector<std::thread> m_threads;
  std::mutex m_mu;
  std::condition_variable m_wake;
  std::shared_ptr<Task> m_task;
  uint64_t m_generation = 0;
  bool m_stop = false;
};

inline SetupPool::SetupPool(int threads) {
  for (int i = 1; i < threads; ++i)
    m_threads.emplace_back([this] {
      uint64_t seen = 0;
      while (true) {
        std::shared_ptr<Task> t;
        {
          std::unique_lock lk(m_mu);
          m_wake.wait(lk, [&] { return m_stop || m_generation != seen; });
          if (m_stop) return;
          seen = m_generation;
          t = m_task;
        }
        work(*t);  // (holding the task: its counters outlive a caller that returned)
      }
    });
}

inline SetupPool::~SetupPool() {
  {
    std::lock_guard lk(m_mu);
    m_stop = true;
  }
  m_wake.notify_all();
  for (auto& t : m_threads) t.join();
}

inline void SetupPool::work(Task& t) {
  // f is touched only for a chunk below k, and the caller waits for those.
  for (size_t c; (c = t.next.fetch_add(1)) < t.k;) {
    try {
      (*t.f)(c);
    } catch (...) {
      std::lock_guard lk(t.mu);
      if (c < t.errorChunk) t.errorChunk = c, t.error = std::current_exception();
    }
    if (t.done.fetch_add(1) + 1 == t.k) {
      std::lock_guard lk(t.mu);
      t.finished.notify_all();
    }
  }
}

inline void SetupPool::run(size_t k, const std::function<void(size_t)>& f) {
  if (k == 0) return;
  auto t = std::make_shared<Task>();
  t->k = k;
  t->f = &f;
  if (!m_threads.empty() && k > 1) {
    {
      std::lock_guard lk(m_mu);
      m_task = t;
      ++m_generation;
    }
    m_wake.notify_all();
  }
  work(*t);
  std::unique_lock lk(t->mu);
  t->finished.wait(lk, [&] { return t->done.load() == k; });
  if (t->error) std::rethrow_exception(t->error);
}

struct SetupThreads {
  SetupPool* pool = nullptr;  // null: the calling thread alone
  // Called (on the calling thread) as each stage of the set-up begins: for
  // a progress line on a terminal. May be empty.
  std::function<void(const char* stage)> progress;

  int size() const { return pool ? pool->size() : 1; }
  void stage(const char* name) const {
    if (progress) progress(name);
  }
  static size_t chunkCount(size_t n, size_t grain) { return (n + grain - 1) / grain; }
  // f(chunk, begin, end) for every chunk [chunk grain, min(n, (chunk + 1) grain)) of [0, n).
  template <class F>
  void forChunks(size_t n, size_t grain, F&& f) const {
    const size_t k = chunkCount(n, grain);
    if (!pool || pool->size() == 1 || k <= 1) {
      for (size_t c = 0; c < k; ++c) f(c, c * grain, std::min(n, (c + 1) * grain));
      return;
    }
    pool->run(k, [&](size_t c) { f(c, c * grain, std::min(n, (c + 1) * grain)); });
  }
  // Sorts by a strict total order `less` (so the result is unique: the same
  // at any thread count): runs sorted on the threads, then merged pairwise.
  template <class T, class Less>
  void sort(std::vector<T>& v, Less less) const {
    const size_t grain = size_t(1) << 14;
    if (size() == 1 || v.size() <= grain) {
      std::sort(v.begin(), v.end(), less);
      return;
    }
    const size_t runs = std::min(chunkCount(v.size(), grain), size_t(4 * size()));
    const size_t len = (v.size() + runs - 1) / runs;
    forChunks(v.size(), len, [&](size_t, size_t b, size_t e) { std::sort(v.begin() + long(b), v.begin() + long(e), less); });
    for (size_t width = len; width < v.size(); width *= 2) {
      const size_t pairs = chunkCount(v.size(), 2 * width);
      forChunks(pairs, 1, [&](size_t p, size_t, size_t) {
        const size_t b = p * 2 * width, m = std::min(v.size(), b + width), e = std::min(v.size(), b + 2 * width);
        if (m < e) std::inplace_merge(v.begin() + long(b), v.begin() + long(m), v.begin() + long(e), less);
      });
    }
  }
};

// The first failure of a parallel check, by position: the same message a
// serial loop would give, whichever thread found it.
struct FirstFailure {
  std::vector<std::string> byChunk;  // "" where the chunk passed
  explicit FirstFailure(size_t chunks) : byChunk(chunks) {}
  const std::string* first() const {
    for (const std::string& s : byChunk)
      if (!s.empty()) return &s;
    return nullptr;
  }
};

}  // namespace tetvr::partition
