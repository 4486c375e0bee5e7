// REINFORCE with a greedy-rollout baseline (Kool et al.; the authors' defaults), on CPU.
// No torch types here: the CLI and the studio drive the trainer through this header.
//
// One step: B fresh instances; the current policy samples a mission on each (Eigen, in
// parallel); the frozen baseline policy flies each greedily (Eigen); one teacher-forced
// LibTorch pass recomputes the sampled decisions' log-probabilities with autograd;
// loss = mean((cost - baseline cost) * log-likelihood); gradient norm clipped; Adam.
// After an epoch the candidate replaces the baseline when its greedy cost on the
// baseline's instance set is lower and a one-sided paired t-test gives p < threshold.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/infer/weights.h"
#include "mrta/train/config.h"
#include "mrta/train/metrics.h"

namespace mrta::train {

/// A training run in a directory: DIR/config.txt, DIR/checkpoint.bin (written atomically
/// after every epoch), DIR/metrics.jsonl, DIR/policy-best.bin (best validation cost),
/// DIR/policy-last.bin.
class Trainer {
 public:
  /// Starts a new run in `dir` (created; must not hold a checkpoint).
  Trainer(const TrainConfig& config, const std::string& dir);
  /// Continues the run in `dir` exactly where its last checkpoint left it. `overrides`
  /// (key=value lines) may change learning_rate (e.g. to decay it past a plateau),
  /// epochs, threads, imitate and imitate_fly, and are written back to DIR/config.txt;
  /// other keys are errors.
  static std::unique_ptr<Trainer> Resume(const std::string& dir, const std::string& overrides = "");
  ~Trainer();

  /// Trains until the configured epochs are done or `*stop` becomes true (checked
  /// between steps; the interrupted epoch is redone from its start on resume, from the
  /// checkpoint at the end of the previous epoch). `onMetric` (optional) sees every
  /// metric line as it is written, from this thread.
  void Run(const std::atomic<bool>* stop, const std::function<void(const Metric&)>& onMetric = {});

  int Epoch() const;  ///< epochs completed
  const TrainConfig& config() const;
  /// The current weights (call from the thread running Run, e.g. inside onMetric).
  infer::WeightFile CurrentWeights() const;

 private:
  Trainer();
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

/// Runs a Trainer on its own thread, for the studio: every method is thread-safe and
/// returns at once (no lock is held across a training step). Pause and Stop take effect
/// after the current step, and both save a checkpoint.
class TrainerThread {
 public:
  enum class State { kIdle, kRunning, kPaused, kStopped, kDone, kFailed };

  explicit TrainerThread(std::unique_ptr<Trainer> trainer);
  /// Stops (saving a checkpoint) and joins.
  ~TrainerThread();

  void Start();   ///< begins training (once)
  void Pause();
  void Resume();
  void Stop();    ///< ends the thread; the run can be resumed later from its directory

  State state() const;
  std::string Error() const;  ///< what went wrong (kFailed)
  /// Metric lines from index `from` on, appended to `out`; returns the next index.
  size_t MetricsSince(size_t from, std::vector<std::string>* out) const;
  /// The weights after the latest step, as an inference network (nullptr before the first).
  std::shared_ptr<const infer::Network> Snapshot() const;

 private:
  void Work();
  struct Shared;
  std::unique_ptr<Shared> m_shared;
};

/// Times the parts of one training epoch at `config` (sampling rollouts, baseline
/// rollouts, forward/backward, optimiser, baseline test) and returns a report.
std::string BenchEpoch(const TrainConfig& config);

/// Times one training step's LibTorch pass alone: `config.batch` missions of
/// `config.tasksMax` tasks and `config.robotsMax` robots with `decisions` recorded
/// decisions each (random inputs of the real shapes: speed does not depend on the values),
/// the encoder forward, the teacher-forced decoder pass and the backward, `repeats` times
/// after two warm-ups; returns their medians. Far less noisy than a whole epoch, for
/// measuring the kernels. The paper context only (throws std::invalid_argument else).
std::string BenchPass(const TrainConfig& config, int decisions, int repeats);

}  // namespace mrta::train
