#include "cli/progress.h"

#include <cstdio>
#include <unistd.h>

namespace mrta::cli {

ProgressBar::ProgressBar(std::string label, int total)
    : m_label(std::move(label)),
      m_total(total),
      m_enabled(::isatty(STDERR_FILENO) != 0 && total > 1),
      m_start(std::chrono::steady_clock::now()),
      m_lastDraw(m_start) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(int done) {
  if (!m_enabled) return;
  std::lock_guard<std::mutex> lock(m_mutex);
  if (m_finished) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < m_total && now - m_lastDraw < std::chrono::milliseconds(100)) return;
  m_lastDraw = now;
  const double elapsed = std::chrono::duration<double>(now - m_start).count();
  const double frac = m_total > 0 ? static_cast<double>(done) / m_total : 1.0;
  const double eta = frac > 0 ? elapsed * (1 - frac) / frac : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(frac * kWidth);
  std::fprintf(stderr, "\r%-12s [%.*s%*s] %d/%d  %.1fs elapsed, ETA %.1fs ", m_label.c_str(),
               filled, "##############################", kWidth - filled, "", done, m_total,
               elapsed, eta);
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (!m_enabled) return;
  std::lock_guard<std::mutex> lock(m_mutex);
  if (m_finished) return;
  m_finished = true;
  std::fprintf(stderr, "\r%*s\r", 100, "");
  std::fflush(stderr);
}

}  // namespace mrta::cli
