// A terminal progress bar on stderr, drawn only when stderr is a terminal.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace mrta::cli {

/// Thread-safe: Update() may be called from worker threads.
class ProgressBar {
 public:
  ProgressBar(std::string label, int total);
  ~ProgressBar();
  void Update(int done);
  void Finish();

 private:
  std::string m_label;
  int m_total;
  bool m_enabled;
  bool m_finished = false;
  std::mutex m_mutex;
  std::chrono::steady_clock::time_point m_start, m_lastDraw;
};

}  // namespace mrta::cli
