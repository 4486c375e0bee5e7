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
#include "mrta/train/run.h"

namespace mrta::train {

/// A training run in a directory: DIR/config.txt, DIR/checkpoint.bin (written atomically
/// after every epoch), DIR/metrics.jsonl, DIR/policy-best.bin (best validation cost),
/// DIR/policy-last.bin.
class Trainer final : public TrainingRun {
 public:
  /// Starts a new run in `dir` (created; must not hold a checkpoint).
  Trainer(const TrainConfig& config, const std::string& dir);
  /// Continues the run in `dir` exactly where its last checkpoint left it. `overrides`
  /// (key=value lines) may change learning_rate (e.g. to decay it past a plateau),
  /// epochs, threads, imitate and imitate_fly, and are written back to DIR/config.txt;
  /// other keys are errors.
  static std::unique_ptr<Trainer> Resume(const std::string& dir, const std::string& overrides = "");
  ~Trainer() override;

  /// TrainingRun: a stop is checked between optimiser steps and saves a checkpoint, from
  /// which a resume continues exactly.
  void Run(const std::atomic<bool>* stop, const std::function<void(const Metric&)>& onMetric = {}) override;
  int Epoch() const override;
  const TrainConfig& config() const override;
  infer::WeightFile CurrentWeights() const override;

 private:
  Trainer();
  /// Resume's configuration and set-up from config.txt's text (every rank's part).
  void ResumeSetup(const std::string& configText, const std::string& overrides);
  struct Impl;
  std::unique_ptr<Impl> m_impl;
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
