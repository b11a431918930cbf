// A progress line on a terminal for the long stages of a big mesh (reading,
// set-up), as the frames have theirs: "tetvr: reading wing.vtu (67 MB):
// 4 s", rewritten in place twice a second by a thread of its own while the
// stage runs, then finished with the stage's time. Nothing is written when
// stderr is not a terminal (a log, a pipe) or on ranks other than 0.
#pragma once
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

namespace tetvr::cli {

class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : m_on(enabled) {}
  ~ProgressLine() { finish(""); }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // Starts (or moves on to) a stage: `label` is shown with the seconds since start().
  void start(const std::string& label) {
    if (!m_on) return;
    {
      std::lock_guard lk(m_mu);
      m_label = label;
      if (!m_running) m_begin = std::chrono::steady_clock::now();
    }
    if (!m_running) {
      m_running = true;
      m_stop = false;
      m_thread = std::thread([this] { loop(); });
    }
  }
  // Ends the line with `done` (e.g. "read in 3.2 s"); "" clears it.
  void finish(const std::string& done) {
    if (!m_running) return;
    {
      std::lock_guard lk(m_mu);
      m_stop = true;
    }
    m_wake.notify_all();
    m_thread.join();
    m_running = false;
    std::fprintf(stderr, "\r\033[K%s%s", done.c_str(), done.empty() ? "" : "\n");
    std::fflush(stderr);
  }

 private:
  void loop() {
    std::unique_lock lk(m_mu);
    while (!m_stop) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_begin).count();
      std::fprintf(stderr, "\r\033[K%s: %.0f s", m_label.c_str(), s);
      std::fflush(stderr);
      m_wake.wait_for(lk, std::chrono::milliseconds(500), [this] { return m_stop; });
    }
  }
  bool m_on;
  bool m_running = false, m_stop = false;
  std::string m_label;
  std::chrono::steady_clock::time_point m_begin;
  std::mutex m_mu;
  std::condition_variable m_wake;
  std::thread m_thread;
};

}  // namespace tetvr::cli
