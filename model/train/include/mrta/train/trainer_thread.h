// A training run on a thread of its own (the studio's training tab). No torch types.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/train/run.h"

namespace mrta::train {

/// Runs a TrainingRun on its own thread, for the studio: every method is thread-safe and
/// returns at once (no lock is held across a training step). Pause and Stop take effect
/// after the current step, and both save a checkpoint.
class TrainerThread {
 public:
  enum class State { kIdle, kRunning, kPaused, kStopped, kDone, kFailed };

  explicit TrainerThread(std::unique_ptr<TrainingRun> run);
  /// Stops (saving a checkpoint) and joins.
  ~TrainerThread();

  void Start();   ///< begins training (once)
  void Pause();
  void Resume();
  void Stop();    ///< ends the thread; the run can be resumed later from its directory
  /// Once the state is kStopped, kDone or kFailed the run is closed (its checkpoint
  /// saved, its directory unlocked): it may be resumed at once, by this process or another.

  State state() const;
  std::string Error() const;  ///< what went wrong (kFailed)
  /// Metric lines from index `from` on, appended to `out`; returns the next index.
  size_t MetricsSince(size_t from, std::vector<std::string>* out) const;
  /// The weights after the latest step, as an inference network (nullptr before the first).
  std::shared_ptr<const infer::Network> Snapshot() const;

 private:
  void Work();
  State Train();  ///< the training loop; the state it ended in (kDone, kStopped)
  struct Shared;
  std::unique_ptr<Shared> m_shared;
};

}  // namespace mrta::train
