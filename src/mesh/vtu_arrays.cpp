#include "mesh/vtu_arrays.hpp"

#include <libdeflate.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>
#include <type_traits>
#include <vector>

#include "mesh/base64.hpp"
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
// A selected block bigger than this is inflated as a stream, kChunk bytes at
// a time (a writer's one block per array would otherwise be held whole).
constexpr size_t kStreamBytes = size_t(16) << 20;
constexpr size_t kChunk = size_t(1) << 20;  // a multiple of every value size

// The values of an array a sink selects: [lo, hi).
struct Window {
  size_t lo = 0, hi = 0;
};
Window windowOf(const ArrayJob& job) {
  const ValueSink& s = job.sink;
  const size_t n = job.source.values;
  if (s.pick) {
    if (s.pick->empty()) return {};
    const size_t k = size_t(s.components);
    return {std::min(n, size_t(s.pick->front()) * k), std::min(n, size_t(s.pick->back()) * k + k)};
  }
  const size_t lo = std::min(n, s.first);
  return {lo, lo + std::min(s.count, n - lo)};
}
// Whether the sink wants any of values [v0, v1).
bool selects(const ArrayJob& job, const Window& w, size_t v0, size_t v1) {
  if (v1 <= w.lo || v0 >= w.hi) return false;
  if (!job.sink.pick) return true;
  const size_t k = size_t(job.sink.components);
  const auto& pick = *job.sink.pick;
  auto it = std::lower_bound(pick.begin(), pick.end(), uint64_t(v0 / k));
  return it != pick.end() && size_t(*it) * k < v1;
}
// The values block b holds whole: [out / ts, (out + outSize) / ts).
std::pair<size_t, size_t> blockValues(const EncodedArray& a, size_t b) {
  const size_t ts = scalarBytes(a.type);
  return {a.blocks[b].out / ts, (a.blocks[b].out + a.blocks[b].outSize) / ts};
}

// A share of one job: blocks [first, last) of a compressed array, or values
// [first, last) of a raw one.
struct Task {
  size_t job, first, last, cost;
};

struct ThreadState {
  libdeflate_decompressor* inflater = nullptr;
  std::unique_ptr<uint8_t[]> scratch;
  size_t scratchSize = 0;
  std::vector<uint8_t> text64;  // bytes decoded from a base64 array left encoded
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
      const ArrayJob& job = m_jobs[j];
      const EncodedArray& a = job.source;
      const size_t ts = scalarBytes(a.type);
      const Window w = windowOf(job);
      if (w.lo >= w.hi) continue;
      const size_t before = m_tasks.size();
      if (a.blocks.empty()) {
        const size_t step = std::max<size_t>(1, kTaskBytes / ts);
        for (size_t v = w.lo; v < w.hi; v += step) {
          const size_t e = std::min(w.hi, v + step);
          if (selects(job, w, v, e)) m_tasks.push_back({j, v, e, (e - v) * ts});
        }
      } else if (!aligned(a)) {
        m_tasks.push_back({j, 0, a.blocks.size(), a.values * ts});  // values across blocks: one piece
      } else {
        for (size_t b = 0; b < a.blocks.size();) {
          const auto [v0, v1] = blockValues(a, b);
          if (v0 >= w.hi) break;
          if (!selects(job, w, v0, v1)) {
            ++b;
            continue;
          }
          size_t e = b, bytes = 0;
          while (e < a.blocks.size() && (e == b || bytes + a.blocks[e].outSize <= kTaskBytes)) {
            const auto [u0, u1] = blockValues(a, e);
            if (e > b && !selects(job, w, u0, u1)) break;
            bytes += a.blocks[e++].outSize;
          }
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

  // n values at src into the sink from its value `at` on; `entry`: the
  // array's index of the first (for messages).
  void put(const ArrayJob& job, const uint8_t* src, size_t n, size_t at, size_t entry) const {
    double bad = 0;
    const size_t i = convert(job.source.type, src, n, job.source.swap, job.sink, at, bad);
    if (i != SIZE_MAX) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", bad);
      fail(job.source, "value " + std::string(buf) + " (entry " + std::to_string(entry + i) + ") out of range [0, 255]");
    }
  }

  // The selected ones of values [v0, v1) of the array, held at src.
  void emit(const ArrayJob& job, const uint8_t* src, size_t v0, size_t v1) const {
    const ValueSink& s = job.sink;
    const size_t ts = scalarBytes(job.source.type);
    if (!s.pick) {
      const Window w = windowOf(job);
      const size_t lo = std::max(v0, w.lo), hi = std::min(v1, w.hi);
      if (lo < hi) put(job, src + (lo - v0) * ts, hi - lo, lo - s.first, lo);
      return;
    }
    const size_t k = size_t(s.components);
    const auto& pick = *s.pick;
    for (auto it = std::lower_bound(pick.begin(), pick.end(), uint64_t(v0 / k)); it != pick.end() && size_t(*it) * k < v1; ++it) {
      const size_t t0 = size_t(*it) * k, lo = std::max(v0, t0), hi = std::min(v1, t0 + k);
      put(job, src + (lo - v0) * ts, hi - lo, size_t(it - pick.begin()) * k + (lo - t0), lo);
    }
  }

  // The array's stored bytes [x, y): in place, or decoded from its base64
  // text (only the characters that hold them) into the thread's buffer.
  const uint8_t* view(const EncodedArray& a, size_t x, size_t y, ThreadState& s) const {
    if (a.text64.empty()) return a.bytes + x;
    const size_t from = a.skip64 + x, to = a.skip64 + y;
    const size_t c0 = from / 3 * 4, c1 = std::min(a.text64.size(), (to + 2) / 3 * 4);
    const std::string_view t = a.text64.substr(c0, c1 - c0);
    const Base64Plan plan = planBase64(t);
    if (plan.badAt != SIZE_MAX || plan.bytes < to - from / 3 * 3) fail(a, "invalid base64 data");
    s.text64.resize(plan.bytes);
    for (const Base64Segment& g : plan.segments)
      if (!decodeBase64Segment(t, g, s.text64.data())) fail(a, "invalid base64 character");
    return s.text64.data() + from % 3;
  }

  void inflate(const EncodedArray& a, size_t b, uint8_t* out, ThreadState& s) const {
    if (!s.inflater && !(s.inflater = libdeflate_alloc_decompressor())) throw std::bad_alloc();
    const auto& k = a.blocks[b];
    size_t got = 0;
    const uint8_t* in = view(a, k.in, k.in + k.inSize, s);
    const libdeflate_result r = libdeflate_zlib_decompress(s.inflater, in, k.inSize, out, k.outSize, &got);
    if (r != LIBDEFLATE_SUCCESS || got != k.outSize)
      fail(a, "corrupt zlib block " + std::to_string(b) + " (" + (r == LIBDEFLATE_SUCCESS ? "wrong size" : inflateError(r)) + ")");
  }

  // Block b inflated kChunk bytes at a time up to its last selected value,
  // each chunk's selected values kept (zlib: libdeflate has no streaming).
  void stream(const ArrayJob& job, size_t b, const Window& w, ThreadState& s) const {
    const EncodedArray& a = job.source;
    const auto& k = a.blocks[b];
    const size_t ts = scalarBytes(a.type), v0 = k.out / ts;
    const size_t need = std::min(k.outSize, (std::min(w.hi, v0 + k.outSize / ts) - v0) * ts);
    auto corrupt = [&](const char* why) { fail(a, "corrupt zlib block " + std::to_string(b) + " (" + why + ")"); };
    z_stream z{};
    if (inflateInit(&z) != Z_OK) throw std::bad_alloc();
    struct End {
      z_stream& z;
      ~End() { inflateEnd(&z); }
    } end{z};
    size_t fed = 0, inLeft = k.inSize;
    uint8_t* chunk = s.buffer(kChunk);
    bool ended = false;
    for (size_t done = 0; done < need;) {
      const size_t want = std::min(kChunk, k.outSize - done);
      z.next_out = chunk;
      z.avail_out = uInt(want);
      while (z.avail_out && !ended) {
        if (!z.avail_in && inLeft) {
          const size_t n = std::min<size_t>(inLeft, a.text64.empty() ? size_t(1) << 30 : kChunk);
          z.next_in = const_cast<Bytef*>(view(a, k.in + fed, k.in + fed + n, s));
          z.avail_in = uInt(n);
          fed += n, inLeft -= n;
        }
        const int r = ::inflate(&z, Z_NO_FLUSH);
        if (r == Z_STREAM_END) ended = true;
        else if (r == Z_BUF_ERROR && !z.avail_in && !inLeft) corrupt("fewer bytes than its header says");
        else if (r != Z_OK) corrupt("invalid data");
      }
      if (z.avail_out) corrupt("fewer bytes than its header says");
      emit(job, chunk, v0 + done / ts, v0 + (done + want) / ts);
      done += want;
      if (done == k.outSize && !ended) {  // all of it: nothing may follow
        uint8_t extra;
        z.next_out = &extra;
        z.avail_out = 1;
        if (!z.avail_in && inLeft) {
          const size_t n = std::min<size_t>(inLeft, kChunk);
          z.next_in = const_cast<Bytef*>(view(a, k.in + fed, k.in + fed + n, s));
          z.avail_in = uInt(n);
          fed += n, inLeft -= n;
        }
        const int r = ::inflate(&z, Z_NO_FLUSH);
        if (r != Z_STREAM_END || z.avail_out == 0) corrupt("more bytes than its header says");
      }
    }
  }

  void runTask(const Task& t, ThreadState& s) const {
    const ArrayJob& job = m_jobs[t.job];
    const EncodedArray& a = job.source;
    const size_t ts = scalarBytes(a.type);
    const Window w = windowOf(job);
    uint8_t* const sinkBytes = static_cast<uint8_t*>(job.sink.data);
    const bool same = direct(a, job.sink) && !job.sink.pick;
    auto shift = [&](size_t at, size_t n) {
      if (job.sink.kind == ValueSink::Kind::Int64) shiftIndices(static_cast<int64_t*>(job.sink.data) + at, n, job.sink.add);
    };
    if (a.blocks.empty()) {
      const size_t n = t.last - t.first;
      const uint8_t* src = view(a, t.first * ts, t.last * ts, s);
      if (same) {
        std::memcpy(sinkBytes + (t.first - w.lo) * ts, src, n * ts);
        shift(t.first - w.lo, n);
      } else {
        emit(job, src, t.first, t.last);
      }
      return;
    }
    if (!aligned(a)) {
      size_t total = 0;
      for (auto& k : a.blocks) total += k.outSize;
      uint8_t* buf = s.buffer(total);
      for (size_t b = 0; b < a.blocks.size(); ++b) inflate(a, b, buf + a.blocks[b].out, s);
      emit(job, buf, 0, total / ts);
      return;
    }
    for (size_t b = t.first; b < t.last; ++b) {
      const auto& k = a.blocks[b];
      const auto [v0, v1] = blockValues(a, b);
      if (!selects(job, w, v0, v1)) continue;
      if (same && k.outSize % ts == 0 && v0 >= w.lo && v1 <= w.hi) {
        inflate(a, b, sinkBytes + (v0 - w.lo) * ts, s);
        shift(v0 - w.lo, v1 - v0);
      } else if (k.outSize > kStreamBytes && (job.sink.pick || v0 < w.lo || v1 > w.hi)) {
        stream(job, b, w, s);
      } else {
        uint8_t* buf = s.buffer(k.outSize);
        inflate(a, b, buf, s);
        emit(job, buf, v0, v1);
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
