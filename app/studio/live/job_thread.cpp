// The desktop's job runner: one worker thread per job, started with the first work.
#include <atomic>
#include <condition_variable>
#include <thread>

#include "live/job.h"

namespace mrta::studio {

struct JobRunner::Impl {
  mutable std::mutex mutex;  // guards the fields below; never held while a slice runs
  std::condition_variable wake;
  Work waiting;
  Finish waitingFinish;
  bool running = false;
  bool quit = false;
  std::atomic<bool> cancel{false};  // the running work stops after its current slice
  std::thread thread;

  void Loop();
};

void JobRunner::Impl::Loop() {
  std::unique_lock<std::mutex> lock(mutex);
  for (;;) {
    wake.wait(lock, [this] { return quit || waiting; });
    if (quit) return;
    Work work = std::move(waiting);
    Finish finish = std::move(waitingFinish);
    waiting = nullptr;
    waitingFinish = nullptr;
    running = true;
    cancel = false;
    lock.unlock();
    try {
      while (!cancel && work() == Slice::kMore) {
      }
    } catch (...) {
      // The work reports its own problems in its results; a throw just ends it.
    }
    work = nullptr;  // its captures go before the UI can see the runner idle
    lock.lock();
    if (finish) finish();
    running = false;
  }
}

JobRunner::JobRunner() : m_impl(std::make_unique<Impl>()) {}

JobRunner::~JobRunner() {
  {
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    m_impl->quit = true;
    m_impl->waiting = nullptr;
    m_impl->waitingFinish = nullptr;
    m_impl->cancel = true;
  }
  m_impl->wake.notify_all();
  if (m_impl->thread.joinable()) m_impl->thread.join();
}

void JobRunner::Submit(Work work, Finish finish) {
  {
    std::lock_guard<std::mutex> lock(m_impl->mutex);
    m_impl->waiting = std::move(work);
    m_impl->waitingFinish = std::move(finish);
    if (!m_impl->thread.joinable()) m_impl->thread = std::thread([impl = m_impl.get()] { impl->Loop(); });
  }
  m_impl->wake.notify_all();
}

void JobRunner::Cancel() {
  std::lock_guard<std::mutex> lock(m_impl->mutex);
  m_impl->waiting = nullptr;
  m_impl->waitingFinish = nullptr;
  if (m_impl->running) m_impl->cancel = true;
}

bool JobRunner::Busy() const {
  std::lock_guard<std::mutex> lock(m_impl->mutex);
  return m_impl->running || m_impl->waiting != nullptr;
}

double RunJobSlices(double /*budgetMs*/) { return 0.0; }

}  // namespace mrta::studio
