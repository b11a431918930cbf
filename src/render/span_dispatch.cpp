// Which span kernel runs: the instruction sets this build holds kernels for
// (TETVR_HAVE_AVX2 / TETVR_HAVE_AVX512, src/CMakeLists.txt) and the CPU has
// (__builtin_cpu_supports, which also checks that the OS saves the wider
// registers).
#include <string>

#include "render/span_kernel.hpp"
#include "tetvr/types.hpp"

namespace tetvr {

namespace {
bool cpuHas(SimdPath p) {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();  // (needed where this runs before main: static initialisers)
#endif
  switch (p) {
    case SimdPath::Scalar:
      return true;
#if defined(__x86_64__) || defined(__i386__)
    case SimdPath::SSE2:
      return true;  // (x86-64's baseline)
#if defined(TETVR_HAVE_AVX2)
    case SimdPath::AVX2:
      return __builtin_cpu_supports("avx2");
#endif
#if defined(TETVR_HAVE_AVX512)
    case SimdPath::AVX512:
      return __builtin_cpu_supports("avx512f");
#endif
#endif
    default:
      return false;
  }
}
}  // namespace

const char* simdPathName(SimdPath p) {
  switch (p) {
    case SimdPath::Auto: return "auto";
    case SimdPath::Scalar: return "scalar";
    case SimdPath::SSE2: return "sse2";
    case SimdPath::AVX2: return "avx2";
    case SimdPath::AVX512: return "avx512";
  }
  return "?";
}

SimdPath parseSimdPath(const std::string& s) {
  for (SimdPath p : {SimdPath::Auto, SimdPath::Scalar, SimdPath::SSE2, SimdPath::AVX2, SimdPath::AVX512})
    if (s == simdPathName(p)) return p;
  throw InputError("simd '" + s + "': expected auto, scalar, sse2, avx2 or avx512");
}

std::vector<SimdPath> availableSimdPaths() {
  std::vector<SimdPath> out;
  for (SimdPath p : {SimdPath::Scalar, SimdPath::SSE2, SimdPath::AVX2, SimdPath::AVX512})
    if (cpuHas(p)) out.push_back(p);
  return out;
}

SimdPath resolveSimdPath(SimdPath p) {
  // Auto: AVX2 where there is AVX2. AVX-512 runs no faster on the machines
  // measured (docs/performance.md), so it is taken only when asked for.
  if (p == SimdPath::Auto) {
    for (SimdPath q : {SimdPath::AVX2, SimdPath::SSE2})
      if (cpuHas(q)) return q;
    return SimdPath::Scalar;
  }
  if (cpuHas(p)) return p;
  std::string have;
  for (SimdPath q : availableSimdPaths()) have += std::string(have.empty() ? "" : ", ") + simdPathName(q);
  throw InputError(std::string("simd ") + simdPathName(p) + ": not available on this CPU or in this build (available: " +
                   have + ")");
}

namespace render {

SpanKernel spanKernel(SimdPath path) {
  switch (path) {
#if defined(__SSE2__)
    case SimdPath::SSE2: return &spanKernelSse2;
#endif
#if defined(TETVR_HAVE_AVX2)
    case SimdPath::AVX2: return &spanKernelAvx2;
#endif
#if defined(TETVR_HAVE_AVX512)
    case SimdPath::AVX512: return &spanKernelAvx512;
#endif
    default: return &spanKernelScalar;
  }
}

}  // namespace render
}  // namespace tetvr
