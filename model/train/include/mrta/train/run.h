// A training run as the programs that drive it see it: no torch types, so that the CLI
// and the studio use runs through the training library they load on demand
// (library.h) without linking LibTorch.
#pragma once

#include <atomic>
#include <functional>

#include "mrta/infer/weights.h"
#include "mrta/train/config.h"
#include "mrta/train/metrics.h"

namespace mrta::train {

/// One run in its directory (trainer.h: Trainer is the implementation). Not thread-safe:
/// one thread drives it (TrainerThread's, or the caller's).
class TrainingRun {
 public:
  virtual ~TrainingRun() = default;
  /// Trains until the configured epochs are done or `*stop` becomes true (checked
  /// between optimiser steps; a checkpoint is saved then). `onMetric` (optional) sees
  /// every metric line as it is written, from this thread.
  virtual void Run(const std::atomic<bool>* stop, const std::function<void(const Metric&)>& onMetric = {}) = 0;
  virtual int Epoch() const = 0;  ///< epochs completed
  virtual const TrainConfig& config() const = 0;
  /// The current weights (from the thread running Run, e.g. inside onMetric).
  virtual infer::WeightFile CurrentWeights() const = 0;
};

}  // namespace mrta::train
