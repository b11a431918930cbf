// What a benchmark reads about its own process: a /proc/self/status figure
// (VmRSS, VmHWM) in bytes, and the CPU time used so far.
#pragma once
#include <sys/resource.h>

#include <cstddef>
#include <fstream>
#include <string>

namespace bench {

inline size_t statusBytes(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return size_t(std::stoull(line.substr(line.find(':') + 1))) * 1024;
  return 0;
}

inline double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace bench
