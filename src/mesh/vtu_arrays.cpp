#include "mesh/vtu_arrays.hpp"

#include <libdeflate.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>
#include <type_traits>

#include "render/worker_pool.hpp"
#include "tetvr/types.hpp"

namespace tetvr::mesh {

bool parseScalar(std::string_view n, Scalar& out) {
  static constexpr std::pair<std::string_view, Scalar> kNames[] = {
      {"Int8", Scalar::Int8},     {"UInt8", Scalar::UInt8},     {"Int16", Scalar::Int16},
      {"UInt16", Scalar::UInt16}, {"Int32", Scalar::Int32},     {"UInt32", Scalar::UInt32},
      {"Int64", Scalar::Int64},   {"UInt64", Scalar::UInt64},   {"Float32", Scalar::Float32},
      {"Float64", Scalar::Float64}};
  for (auto& [name, s] : kNames)
    if (n == name) {
      out = s;
      return true;
    }
  return false;
}

size_t scalarBytes(Scalar s) {
  switch (s) {
    case Scalar::Int8: case Scalar::UInt8: return 1;
    case Scalar::Int16: case Scalar::UInt16: return 2;
    case Scalar::Int32: case Scalar::UInt32: case Scalar::Float32: return 4;
    default: return 8;
  }
}

namespace {

template <class T>
T load(const uint8_t* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof v);
  if constexpr (sizeof(T) > 1) {
    if (swap) {
      using U = std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>;
      U u;
      std::memcpy(&u, &v, sizeof u);
      if constexpr (sizeof(T) == 2) u = __builtin_bswap16(u);
      else if constexpr (sizeof(T) == 4) u = __builtin_bswap32(u);
      else u = __builtin_bswap64(u);
      std::memcpy(&v, &u, sizeof v);
    }
  }
  return v;
}

// An index from any stored type: a non-integer or unrepresentable value
// becomes -1 (which validate() reports as out of range), never undefined
// behaviour; non-negative ones are shifted by the piece's first point.
template <class S>
int64_t toIndex(S v, int64_t add) {
  int64_t x;
  if constexpr (std::is_floating_point_v<S>) {
    if (!(v >= -9.2e18 && v <= 9.2e18)) return -1;
    x = int64_t(v);
  } else if constexpr (std::is_same_v<S, uint64_t>) {
    if (v > uint64_t(INT64_MAX)) return -1;
    x = int64_t(v);
  } else {
    x = int64_t(v);
  }
  return x >= 0 && x <= INT64_MAX - add ? x + add : x;
}

// Converts n values at src into the sink from value `at` on. Returns the
// index of the first value a byte sink cannot hold (its value in `bad`),
// or SIZE_MAX.
template <class S>
size_t convertAs(const uint8_t* src, size_t n, bool swap, const ValueSink& sink, size_t at, double& bad) {
  switch (sink.kind) {
    case ValueSink::Kind::Double: {
      double* d = static_cast<double*>(sink.data) + at;
      for (size_t i = 0; i < n; ++i) d[i] = double(load<S>(src + i * sizeof(S), swap));
      break;
    }
    case ValueSink::Kind::Int64: {
      int64_t* d = static_cast<int64_t*>(sink.data) + at;
      for (size_t i = 0; i < n; ++i) d[i] = toIndex(load<S>(src + i * sizeof(S), swap), sink.add);
      break;
    }
    case ValueSink::Kind::Byte: {
      uint8_t* d = static_cast<uint8_t*>(sink.data) + at;
      for (size_t i = 0; i < n; ++i) {
        const S v = load<S>(src + i * sizeof(S), swap);
        if (!(v >= 0 && v <= 255)) {
          bad = double(v);
          return i;
        }
        d[i] = uint8_t(v);
      }
      break;
    }
  }
  return SIZE_MAX;
}

size_t convert(Scalar t, const uint8_t* src, size_t n, bool swap, const ValueSink& sink, size_t at, double& bad) {
  switch (t) {
    case Scalar::Int8: return convertAs<int8_t>(src, n, swap, sink, at, bad);
    case Scalar::UInt8: return convertAs<uint8_t>(src, n, swap, sink, at, bad);
    case Scalar::Int16: return convertAs<int16_t>(src, n, swap, sink, at, bad);
    case Scalar::UInt16: return convertAs<uint16_t>(src, n, swap, sink, at, bad);
    case Scalar::Int32: return convertAs<int32_t>(src, n, swap, sink, at, bad);
    case Scalar::UInt32: return convertAs<uint32_t>(src, n, swap, sink, at, bad);
    case Scalar::Int64: return convertAs<int64_t>(src, n, swap, sink, at, bad);
    case Scalar::UInt64: return convertAs<uint64_t>(src, n, swap, sink, at, bad);
    case Scalar::Float32: return convertAs<float>(src, n, swap, sink, at, bad);
    case Scalar::Float64: return convertAs<double>(src, n, swap, sink, at, bad);
  }
  return SIZE_MAX;
}

// The stored values are already what the sink holds: decode straight into it.
bool direct(const EncodedArray& a, const ValueSink& s) {
  if (a.swap) return false;
  switch (s.kind) {
    case ValueSink::Kind::Double: return a.type == Scalar::Float64;
    case ValueSink::Kind::Int64: return a.type == Scalar::Int64 || a.type == Scalar::UInt64;
    case ValueSink::Kind::Byte: return a.type == Scalar::UInt8;
  }
  return false;
}

void shiftIndices(int64_t* d, size_t n, int64_t add) {
  if (!add) return;
  for (size_t i = 0; i < n; ++i)
    if (d[i] >= 0 && d[i] <= INT64_MAX - add) d[i] += add;
}

constexpr size_t kTaskBytes = size_t(4) << 20;  // decoded bytes per task: enough to amortize, small enough to balance

// A share of one job: blocks [first, last) of a compressed array, or values
// [first, last) of a raw one.
struct Task {
  size_t job, first, last, cost;
};

struct ThreadState {
  libdeflate_decompressor* inflater = nullptr;
  std::unique_ptr<uint8_t[]> scratch;
  size_t scratchSize = 0;
  ~ThreadState() {
    if (inflater) libdeflate_free_decompressor(inflater);
  }
  uint8_t* buffer(size_t n) {
    if (n > scratchSize) {
      scratch.reset(new uint8_t[n]);
      scratchSize = n;
    }
    return scratch.get();
  }
};

const char* inflateError(libdeflate_result r) {
  switch (r) {
    case LIBDEFLATE_BAD_DATA: return "invalid data";
    case LIBDEFLATE_SHORT_OUTPUT: return "fewer bytes than its header says";
    case LIBDEFLATE_INSUFFICIENT_SPACE: return "more bytes than its header says";
    default: return "wrong size";
  }
}

class Decoder {
 public:
  Decoder(std::vector<ArrayJob>& jobs, const std::string& file) : m_jobs(jobs), m_file(file) {}

  void run(int threads) {
    plan();
    m_remaining = std::make_unique<std::atomic<size_t>[]>(m_jobs.size());
    for (size_t j = 0; j < m_jobs.size(); ++j) m_remaining[j] = m_perJob[j];
    for (size_t j = 0; j < m_jobs.size(); ++j)
      if (!m_perJob[j]) freeOwned(j);
    // Largest first, so that one big block does not start last.
    std::vector<size_t> order(m_tasks.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return m_tasks[a].cost > m_tasks[b].cost; });
    m_errors.assign(m_tasks.size(), std::string());
    const int T = std::max(1, std::min<int>(threads, int(m_tasks.size())));
    std::vector<ThreadState> state(static_cast<size_t>(T));
    std::atomic<size_t> next{0};
    auto work = [&](int t) {
      while (true) {
        const size_t k = next.fetch_add(1);
        if (k >= order.size()) return;
        const size_t i = order[k];
        // Tasks after a failed one need not run: the first failure (in
        // file order) is the one reported, whatever the timing.
        if (i < m_firstFailure.load()) {
          try {
            runTask(m_tasks[i], state[size_t(t)]);
          } catch (const InputError& e) {
            m_errors[i] = e.what();
            size_t f = m_firstFailure.load();
            while (i < f && !m_firstFailure.compare_exchange_weak(f, i)) {
            }
          }
        }
        if (--m_remaining[m_tasks[i].job] == 0) freeOwned(m_tasks[i].job);
      }
    };
    if (T == 1) work(0);
    else render::WorkerPool(T).run(work);
    if (m_firstFailure.load() != SIZE_MAX) throw InputError(m_errors[m_firstFailure.load()]);
  }

 private:
  void plan() {
    m_perJob.assign(m_jobs.size(), 0);
    for (size_t j = 0; j < m_jobs.size(); ++j) {
      const EncodedArray& a = m_jobs[j].source;
      const size_t ts = scalarBytes(a.type), want = std::min(a.values, m_jobs[j].sink.count);
      if (!want) continue;
      const size_t before = m_tasks.size();
      if (a.blocks.empty()) {
        const size_t step = std::max<size_t>(1, kTaskBytes / ts);
        for (size_t v = 0; v < want; v += step) m_tasks.push_back({j, v, std::min(want, v + step), std::min(want - v, step) * ts});
      } else if (!aligned(a)) {
        m_tasks.push_back({j, 0, a.blocks.size(), a.values * ts});  // values across blocks: one piece
      } else {
        for (size_t b = 0; b < a.blocks.size();) {
          if (a.blocks[b].out / ts >= want) break;
          size_t e = b, bytes = 0;
          while (e < a.blocks.size() && (e == b || bytes + a.blocks[e].outSize <= kTaskBytes) && a.blocks[e].out / ts < want)
            bytes += a.blocks[e++].outSize;
          m_tasks.push_back({j, b, e, bytes});
          b = e;
        }
      }
      m_perJob[j] = m_tasks.size() - before;
    }
  }

  // Every block but the last holds whole values.
  static bool aligned(const EncodedArray& a) {
    const size_t ts = scalarBytes(a.type);
    for (size_t b = 0; b + 1 < a.blocks.size(); ++b)
      if (a.blocks[b].outSize % ts) return false;
    return true;
  }

  [[noreturn]] void fail(const EncodedArray& a, const std::string& what) const {
    throw InputError(m_file + ": " + a.what + ": " + what + ", " + a.where);
  }

  void put(const ArrayJob& job, const uint8_t* src, size_t n, size_t at) const {
    double bad = 0;
    const size_t i = convert(job.source.type, src, n, job.source.swap, job.sink, at, bad);
    if (i != SIZE_MAX) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", bad);
      fail(job.source, "value " + std::string(buf) + " (entry " + std::to_string(at + i) + ") out of range [0, 255]");
    }
  }

  void inflate(const EncodedArray& a, size_t b, uint8_t* out, ThreadState& s) const {
    if (!s.inflater && !(s.inflater = libdeflate_alloc_decompressor())) throw std::bad_alloc();
    const auto& k = a.blocks[b];
    size_t got = 0;
    const libdeflate_result r = libdeflate_zlib_decompress(s.inflater, a.bytes + k.in, k.inSize, out, k.outSize, &got);
    if (r != LIBDEFLATE_SUCCESS || got != k.outSize)
      fail(a, "corrupt zlib block " + std::to_string(b) + " (" + (r == LIBDEFLATE_SUCCESS ? "wrong size" : inflateError(r)) + ")");
  }

  void runTask(const Task& t, ThreadState& s) const {
    const ArrayJob& job = m_jobs[t.job];
    const EncodedArray& a = job.source;
    const size_t ts = scalarBytes(a.type), want = std::min(a.values, job.sink.count);
    uint8_t* const sinkBytes = static_cast<uint8_t*>(job.sink.data);
    const bool same = direct(a, job.sink);
    if (a.blocks.empty()) {
      const size_t n = t.last - t.first;
      if (same) {
        std::memcpy(sinkBytes + t.first * ts, a.bytes + t.first * ts, n * ts);
        if (job.sink.kind == ValueSink::Kind::Int64) shiftIndices(static_cast<int64_t*>(job.sink.data) + t.first, n, job.sink.add);
      } else {
        put(job, a.bytes + t.first * ts, n, t.first);
      }
      return;
    }
    if (!aligned(a)) {
      size_t total = 0;
      for (auto& k : a.blocks) total += k.outSize;
      uint8_t* buf = s.buffer(total);
      for (size_t b = 0; b < a.blocks.size(); ++b) inflate(a, b, buf + a.blocks[b].out, s);
      put(job, buf, want, 0);
      return;
    }
    for (size_t b = t.first; b < t.last; ++b) {
      const auto& k = a.blocks[b];
      const size_t first = k.out / ts, n = std::min(k.outSize / ts, want - std::min(want, first));
      if (!n) continue;
      if (same && k.outSize % ts == 0 && first + n == first + k.outSize / ts) {
        inflate(a, b, sinkBytes + k.out, s);
        if (job.sink.kind == ValueSink::Kind::Int64) shiftIndices(static_cast<int64_t*>(job.sink.data) + first, n, job.sink.add);
      } else {
        uint8_t* buf = s.buffer(k.outSize);
        inflate(a, b, buf, s);
        put(job, buf, n, first);
      }
    }
  }

  void freeOwned(size_t j) { std::vector<uint8_t>().swap(m_jobs[j].owned); }

  std::vector<ArrayJob>& m_jobs;
  const std::string& m_file;
  std::vector<Task> m_tasks;
  std::vector<size_t> m_perJob;
  std::unique_ptr<std::atomic<size_t>[]> m_remaining;
  std::vector<std::string> m_errors;
  std::atomic<size_t> m_firstFailure{SIZE_MAX};
};

}  // namespace

void decodeArrays(std::vector<ArrayJob>& jobs, int threads, const std::string& file) { Decoder(jobs, file).run(threads); }

}  // namespace tetvr::mesh
