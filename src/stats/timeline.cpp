#include "stats/timeline.hpp"

#include <algorithm>
#include <chrono>
#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace tetvr::stats {

const char* componentName(Component c) {
  static const char* names[kComponents] = {"t_init", "t_scvt", "t_merge", "t_misc",    "t_copy",   "t_poll",
                                           "t_send", "t_recv", "send_wait", "recv_wait", "sync_wait"};
  return names[int(c)];
}

uint64_t ticks() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

double secondsPerTick() {
  static const double s = [] {
    using C = std::chrono::steady_clock;
    auto t0 = C::now();
    uint64_t k0 = ticks();
    while (C::now() - t0 < std::chrono::milliseconds(20)) {
    }
    uint64_t k1 = ticks();
    double sec = std::chrono::duration<double>(C::now() - t0).count();
    return k1 > k0 ? sec / double(k1 - k0) : 1e-9;
  }();
  return s;
}

double switchCostSeconds() {
  static const double s = [] {
    // The least of several short runs: a run that was descheduled (a loaded
    // machine) must not inflate the cost that is subtracted.
    Timeline t;
    t.start(Component::Misc);
    const int n = 1000;
    double best = 1e300;
    for (int rep = 0; rep < 20; ++rep) {
      uint64_t a = ticks();
      for (int i = 0; i < n; ++i) t.to(i & 1 ? Component::Scvt : Component::Merge);
      uint64_t b = ticks();
      best = std::min(best, double(b - a) * secondsPerTick() / n);
    }
    return best;
  }();
  return s;
}

void Timeline::start(Component c) {
  m_ticks.fill(0);
  m_switches.fill(0);
  m_cur = c;
  m_begin = m_last = ticks();
}

std::array<double, kComponents> Timeline::finish() {
  uint64_t t = ticks();
  m_ticks[size_t(m_cur)] += t - m_last;
  m_last = t;
  const double spt = secondsPerTick(), cost = switchCostSeconds();
  m_wall = double(t - m_begin) * spt;
  std::array<double, kComponents> out{};
  for (int i = 0; i < kComponents; ++i) {
    double v = double(m_ticks[size_t(i)]) * spt - double(m_switches[size_t(i)]) * cost;
    out[size_t(i)] = v > 0 ? v : 0;
  }
  return out;
}

}  // namespace tetvr::stats
