// Times readMesh() on one file (bench/big_mesh.sh runs it once per round, so
// that each read has a process, and so a peak, of its own). Threads:
// TETVR_THREADS, as for every tetvr program. Prints one line:
//   read_s=<wall seconds> cpu_s=<user + system seconds, all threads> cells=<n> points=<n>
//   peak_bytes=<VmHWM> before_bytes=<VmRSS before reading>
// `tetvr_bench_read --threads` prints the thread count the readers use.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include "process_stats.hpp"
#include "tetvr/mesh.hpp"
#include "tetvr/renderer.hpp"

using bench::cpuSeconds;
using bench::statusBytes;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s MESH\n", argv[0]);
    return 2;
  }
  try {
    if (std::string(argv[1]) == "--threads") {
      std::printf("%d\n", tetvr::defaultThreadCount());
      return 0;
    }
    const size_t before = statusBytes("VmRSS:");
    const double c0 = cpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    const tetvr::UnstructuredGrid g = tetvr::readMesh(argv[1]);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpuSeconds() - c0;
    std::printf("read_s=%.3f cpu_s=%.3f cells=%zu points=%zu peak_bytes=%zu before_bytes=%zu\n", s, cpu, g.cellCount(),
                g.pointCount(), statusBytes("VmHWM:"), before);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
