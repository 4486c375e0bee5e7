// TrainerThread: a Trainer on its own thread, for the studio (trainer.h).
#include <condition_variable>
#include <mutex>
#include <thread>

#include "mrta/train/trainer_thread.h"

namespace mrta::train {

struct TrainerThread::Shared {
  std::unique_ptr<TrainingRun> trainer;
  mutable std::mutex mutex;
  std::condition_variable wake;
  State state = State::kIdle;
  bool pauseRequested = false, stopRequested = false;
  std::atomic<bool> interrupt{false};  // read by Trainer::Run between steps
  std::vector<std::string> metrics;
  std::shared_ptr<const infer::Network> snapshot;
  std::string error;
  std::thread thread;
};

TrainerThread::TrainerThread(std::unique_ptr<TrainingRun> trainer) : m_shared(std::make_unique<Shared>()) {
  m_shared->trainer = std::move(trainer);
}

TrainerThread::~TrainerThread() {
  Stop();
  if (m_shared->thread.joinable()) m_shared->thread.join();
}

void TrainerThread::Start() {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  if (m_shared->state != State::kIdle) return;
  m_shared->state = State::kRunning;
  m_shared->thread = std::thread([this] { Work(); });
}

void TrainerThread::Pause() {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  if (m_shared->state != State::kRunning) return;
  m_shared->pauseRequested = true;
  m_shared->interrupt = true;
}

void TrainerThread::Resume() {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  m_shared->pauseRequested = false;
  m_shared->wake.notify_all();
}

void TrainerThread::Stop() {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  m_shared->stopRequested = true;
  m_shared->interrupt = true;
  m_shared->wake.notify_all();
}

TrainerThread::State TrainerThread::state() const {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  return m_shared->state;
}

std::string TrainerThread::Error() const {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  return m_shared->error;
}

size_t TrainerThread::MetricsSince(size_t from, std::vector<std::string>* out) const {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  for (size_t i = from; i < m_shared->metrics.size(); ++i) out->push_back(m_shared->metrics[i]);
  return m_shared->metrics.size();
}

std::shared_ptr<const infer::Network> TrainerThread::Snapshot() const {
  std::lock_guard<std::mutex> lock(m_shared->mutex);
  return m_shared->snapshot;
}

void TrainerThread::Work() {
  Shared& s = *m_shared;
  State last = State::kFailed;
  std::string error;
  try {
    last = Train();
  } catch (const std::exception& e) {
    error = e.what();
  }
  // The run is closed before its final state shows: its directory is unlocked (RunLock),
  // so that whoever sees kStopped, kDone or kFailed may resume it while this object lives
  // on to show the metrics.
  std::unique_ptr<TrainingRun> run;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    run = std::move(s.trainer);
  }
  run.reset();
  std::lock_guard<std::mutex> lock(s.mutex);
  s.error = error;
  s.state = last;
}

TrainerThread::State TrainerThread::Train() {
  Shared& s = *m_shared;
  TrainingRun& trainer = *s.trainer;
  for (;;) {
    // Train until done or interrupted; the snapshot and metrics are built here, on the
    // training thread, and swapped in under the lock.
    trainer.Run(&s.interrupt, [&](const Metric& m) {
      auto net = std::make_shared<const infer::Network>(trainer.CurrentWeights());
      std::lock_guard<std::mutex> lock(s.mutex);
      s.metrics.push_back(m.json);
      s.snapshot = std::move(net);
    });
    std::unique_lock<std::mutex> lock(s.mutex);
    if (!s.interrupt) return State::kDone;
    if (s.stopRequested) return State::kStopped;
    s.state = State::kPaused;
    s.wake.wait(lock, [&] { return !s.pauseRequested || s.stopRequested; });
    if (s.stopRequested) return State::kStopped;
    s.interrupt = false;
    s.state = State::kRunning;
  }
}

}  // namespace mrta::train
