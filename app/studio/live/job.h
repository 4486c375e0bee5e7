// Work off the UI thread, one mechanism for all of it: a Job runs one piece of work at a
// time, in slices, and hands its results to the UI through a one-slot outbox. The UI
// submits work (a newer submission replaces work that has not started), cancels it, and
// polls for the newest result; the work owns copies of its inputs, so nothing mutable is
// shared with the UI, and the outbox's lock is held only to move a result in or out.
//
// Where the slices run is the runner's business (live/job_thread.cpp: one worker thread
// per job). A runner without threads (the web build) calls them from RunJobSlices() in
// the main loop instead; the jobs themselves do not change.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

namespace mrta::studio {

/// What a slice of work returns: call again for the next slice, or the work is finished.
enum class Slice { kMore, kDone };

/// Runs one piece of work at a time, slice by slice, with at most one piece waiting.
/// Untyped: Job<Result> below is what the studio uses. Owned and called by one thread
/// (the UI's); the slices run on the runner's worker thread (or inside RunJobSlices).
class JobRunner {
 public:
  /// One slice of the work. It must not throw (an exception ends the work).
  using Work = std::function<Slice()>;
  /// Runs once the work has ended (last slice, cancel or throw), as Busy() turns false:
  /// whoever sees the runner idle sees what `finish` did. Keep it short.
  using Finish = std::function<void()>;

  JobRunner();
  /// Cancels (see Cancel) and waits for a slice in progress.
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  /// Queues `work`, replacing work that is waiting (whose `finish` never runs); work
  /// already running goes on.
  void Submit(Work work, Finish finish = nullptr);
  /// Drops the waiting work; the running work stops after its current slice.
  void Cancel();
  /// Work is waiting or running.
  bool Busy() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

/// Gives runners without threads up to `budgetMs` of the calling (UI) thread for their
/// slices; call once per frame. Returns the longest slice it ran (ms, 0 if none: what a
/// frame overran its budget by at most). The threaded runner needs no time and returns 0
/// at once.
double RunJobSlices(double budgetMs);

/// Where a job's work puts its results. Publish() is called by the work (any thread);
/// a result not taken yet is replaced by a newer one.
template <class Result>
class JobOutbox {
 public:
  void Publish(Result result) {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_latest = std::move(result);
  }
  /// Moves a result waiting in `from` here.
  void Forward(JobOutbox& from) {
    if (std::optional<Result> r = from.Take()) Publish(std::move(*r));
  }
  /// The newest result published since the last Take, or nothing.
  std::optional<Result> Take() {
    std::lock_guard<std::mutex> lock(m_mutex);
    return std::exchange(m_latest, std::nullopt);
  }

 private:
  std::mutex m_mutex;
  std::optional<Result> m_latest;
};

/// A job whose work hands `Result`s (whole snapshots, partial or final) to the UI.
/// Owned and called by one thread (the UI's).
template <class Result>
class Job {
 public:
  /// One slice of the work; it may publish to the outbox as often as it likes.
  using Work = std::function<Slice(JobOutbox<Result>& out)>;

  Job() = default;
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  /// Queues `work`, replacing work that is waiting; work already running goes on and its
  /// results still arrive. Results not polled yet are kept.
  void Submit(Work work) {
    // The work publishes into an outbox of its own; what it published is forwarded after
    // each slice, and its last result as the job ends, so that a job seen idle has
    // delivered everything.
    auto own = std::make_shared<JobOutbox<Result>>();
    m_runner.Submit(
        [own, out = &m_outbox, work = std::move(work)]() {
          const Slice slice = work(*own);
          if (slice == Slice::kMore) out->Forward(*own);
          return slice;
        },
        [own, out = &m_outbox]() { out->Forward(*own); });
  }
  /// Drops the waiting work; the running work stops after its current slice.
  void Cancel() { m_runner.Cancel(); }
  /// Work is waiting or running. Once it is false, every result of the work that ran is
  /// waiting for Poll (or was polled); work replaced while waiting never runs.
  bool Busy() const { return m_runner.Busy(); }
  /// The newest result published since the last Poll (older ones are dropped), or nothing.
  std::optional<Result> Poll() { return m_outbox.Take(); }

 private:
  JobOutbox<Result> m_outbox;
  JobRunner m_runner;  // declared last, destroyed first: no slice outlives the outbox
};

}  // namespace mrta::studio
