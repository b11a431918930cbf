// Where a rank's frame time goes: the eleven components of the paper's
// Table 1. The frame is one timeline; to(c) closes the current interval and
// charges it to the current component, so the components tile the frame.
// The clock is the CPU's time-stamp counter (a few ns a read), calibrated
// against the steady clock; the cost of a switch is measured once and
// subtracted from the component each switch leaves, as the paper did.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "tetvr/renderer.hpp"

namespace tetvr::stats {

enum class Component : int {
  Init,      // t_init: view transform, start of frame
  Scvt,      // t_scvt: scan conversion of local cells
  Merge,     // t_merge: sorting and merging segments, final compositing
  Misc,      // t_misc: tree traversal, culling, control
  Copy,      // t_copy: placing segments in output buffers
  Poll,      // t_poll: checking for arrived buffers
  Send,      // t_send: starting sends
  Recv,      // t_recv: receiving buffers (re-posting receives)
  SendWait,  // send_wait: every buffer to a destination in flight, nothing to merge
  RecvWait,  // recv_wait: own cells done, waiting for segments
  SyncWait,  // sync_wait: termination and end-of-frame synchronisation
  Count
};
constexpr int kComponents = int(Component::Count);
const char* componentName(Component c);  // "t_init", ..., "sync_wait"

uint64_t ticks();            // the time-stamp counter
double secondsPerTick();     // calibrated once
double switchCostSeconds();  // measured cost of one to() call

class Timeline {
 public:
  void start(Component c);
  void to(Component c) {
    if (c == m_cur) return;  // no interval to close: no timer read, no cost
    uint64_t t = ticks();
    m_ticks[size_t(m_cur)] += t - m_last;
    ++m_switches[size_t(m_cur)];
    m_last = t;
    m_cur = c;
  }
  Component current() const { return m_cur; }
  // Closes the timeline; returns seconds per component (switch cost removed).
  std::array<double, kComponents> finish();
  double wallSeconds() const { return m_wall; }

 private:
  Component m_cur = Component::Init;
  uint64_t m_last = 0, m_begin = 0;
  std::array<uint64_t, kComponents> m_ticks{}, m_switches{};
  double m_wall = 0;
};

// Switches to `c` for a scope, then back.
class Scoped {
 public:
  Scoped(Timeline* t, Component c) : m_t(t), m_prev(t ? t->current() : c) {
    if (m_t) m_t->to(c);
  }
  ~Scoped() {
    if (m_t) m_t->to(m_prev);
  }

 private:
  Timeline* m_t;
  Component m_prev;
};

// FrameTimes as the timeline's array, indexed by Component, and back.
std::array<double, kComponents> asArray(const FrameTimes& t);
void toFrameTimes(const std::array<double, kComponents>& a, FrameTimes& t);

}  // namespace tetvr::stats
