// Baselines of REINFORCE (after Kool et al.'s reinforce_baselines.py): what each sampled
// mission's cost is compared with, and the test that replaces the rollout policy.
#pragma once

#include <memory>
#include <vector>

#include "mrta/infer/weights.h"
#include "mrta/train/config.h"
#include "mrta/train/metrics.h"
#include "communicator.h"
#include "rollout.h"

namespace mrta::train {

/// What a baseline keeps in a run's checkpoint.
struct BaselineState {
  infer::WeightFile policy;  ///< the rollout baseline's frozen policy
  int generation = 0;        ///< its test set, redrawn after each replacement
  double ema = 0.0;          ///< warm-up: the exponential average of the step costs
  bool emaReady = false;
};

/// One run's baseline. Not thread-safe: the training thread's alone.
class Baseline {
 public:
  virtual ~Baseline() = default;
  /// The baseline cost of each mission of a REINFORCE step of epoch `epoch`: `sampled`,
  /// flown on `problems` (with samples > 1, consecutive copies of each instance).
  virtual std::vector<double> Eval(const ProblemList& problems, const RolloutBatch& sampled, int epoch) = 0;
  /// After epoch `epoch`, with the candidate's weights: the baseline test and maybe a
  /// replacement; fills m's candidate and baseline costs, p-value and replacement.
  virtual void EpochCallback(const infer::WeightFile& candidate, int epoch, EpochMetrics* m) = 0;
  virtual BaselineState State() const = 0;
  virtual void Restore(const BaselineState& state) = 0;
};

/// The baseline a run's settings ask for, starting from the policy `initial`:
/// - the greedy rollout of a frozen policy, replaced after an epoch when the candidate's
///   greedy cost on the baseline's test set is lower and a one-sided paired t-test gives
///   p < baseline_p_value (the test set is then redrawn);
/// - warmup=1: in epoch 0 the exponential average of the step costs instead, and the
///   candidate becomes the rollout policy at the end of it;
/// - samples > 1: the mean cost of the same instance's other samples (leave-one-out, Kool
///   et al. 2019); the rollout test still runs after every epoch, for the log.
/// `threads` as the run's (0 = every core). With `comm` (data-parallel runs), Eval sees
/// this rank's shard of a step (whole instances with their samples) and the test set is
/// shared among the ranks; every rank reaches the same decisions as one process.
std::unique_ptr<Baseline> MakeBaseline(const TrainConfig& config, const infer::WeightFile& initial, int threads,
                                       Communicator* comm = nullptr);

/// The one-sided paired t-test of "candidate < baseline": the p-value.
double PairedPValue(const std::vector<double>& candidate, const std::vector<double>& baseline);

}  // namespace mrta::train
