// The web's job runner: no threads. Every job's slices run on the UI thread, inside
// RunJobSlices(), which the main loop calls once per frame with a time budget: the job
// created first that has work runs a slice, again and again, until the budget is spent.
// Creation order is priority order: the planner (the map's mission, what the user waits
// for) comes before the comparison and the terrain picture. A slice is the work's own
// unit (a few milliseconds of flying, a band of terrain rows), so a frame overruns its
// budget by at most one slice.
#include <algorithm>
#include <chrono>
#include <vector>

#include "live/job.h"

namespace mrta::studio {

namespace {

double NowMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// A runner's work: the one running and the one waiting.
struct Slot {
  JobRunner::Work running, waiting;
  JobRunner::Finish runningFinish, waitingFinish;
  bool cancel = false;  // the running work stops before its next slice

  /// Runs one slice of the running work (starting the waiting one first if idle);
  /// false if there was nothing to run.
  bool RunOneSlice();
  /// Ends the running work: its `finish` runs as the runner turns idle.
  void EndRunning();
};

/// Every live runner, in the order created (the UI thread's only).
std::vector<Slot*>& Runners() {
  static std::vector<Slot*> runners;
  return runners;
}

bool Slot::RunOneSlice() {
  if (!running) {
    if (!waiting) return false;
    running = std::move(waiting);
    runningFinish = std::move(waitingFinish);
    waiting = nullptr;
    waitingFinish = nullptr;
    cancel = false;
  }
  if (cancel) {
    EndRunning();
    return true;
  }
  Slice slice = Slice::kDone;
  try {
    slice = running();
  } catch (...) {
    // The work reports its own problems in its results; a throw just ends it.
  }
  if (slice == Slice::kDone) EndRunning();
  return true;
}

void Slot::EndRunning() {
  running = nullptr;  // its captures go before anyone sees the runner idle
  JobRunner::Finish finish = std::move(runningFinish);
  runningFinish = nullptr;
  if (finish) finish();
}

}  // namespace

struct JobRunner::Impl : Slot {};

JobRunner::JobRunner() : m_impl(std::make_unique<Impl>()) { Runners().push_back(m_impl.get()); }

JobRunner::~JobRunner() {
  std::vector<Slot*>& runners = Runners();
  for (size_t i = 0; i < runners.size(); ++i) {
    if (runners[i] == m_impl.get()) runners.erase(runners.begin() + static_cast<std::ptrdiff_t>(i));
  }
  // No slice is in progress (they run inside RunJobSlices on this thread): drop the work.
}

void JobRunner::Submit(Work work, Finish finish) {
  m_impl->waiting = std::move(work);
  m_impl->waitingFinish = std::move(finish);
}

void JobRunner::Cancel() {
  m_impl->waiting = nullptr;
  m_impl->waitingFinish = nullptr;
  if (m_impl->running) m_impl->cancel = true;
}

bool JobRunner::Busy() const { return m_impl->running != nullptr || m_impl->waiting != nullptr; }

double RunJobSlices(double budgetMs) {
  const double start = NowMs();
  double longest = 0.0;
  for (;;) {
    bool ran = false;
    for (Slot* slot : Runners()) {
      const double sliceStart = NowMs();
      if (slot->RunOneSlice()) {
        longest = std::max(longest, NowMs() - sliceStart);
        ran = true;
        break;  // a slice may create or end runners: look again from the first
      }
    }
    if (!ran || NowMs() - start >= budgetMs) return longest;
  }
}

}  // namespace mrta::studio
