// The set-up's work on a rank's threads (assembly, canonical ordering,
// orientation, the k-d tree). Work is cut into fixed chunks whose results
// depend only on the chunk, and combined in chunk order, so the result is
// the same, bit for bit, for any thread count; which thread runs a chunk
// only changes the time.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "render/worker_pool.hpp"

namespace tetvr::partition {

struct SetupThreads {
  render::WorkerPool* pool = nullptr;  // null: the calling thread alone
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
    std::atomic<size_t> next{0};
    pool->run([&](int) {
      for (size_t c; (c = next.fetch_add(1, std::memory_order_relaxed)) < k;) f(c, c * grain, std::min(n, (c + 1) * grain));
    });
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
