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

#include "mrta/infer/config.h"
#include "mrta/infer/network.h"
#include "mrta/sim/scenario.h"

namespace mrta::train {

/// Every setting of a run. Text form: key=value lines (ToText / FromText).
struct TrainConfig {
  infer::ModelConfig model;        ///< model.* keys
  // Instances: per batch, a task count and a fleet size drawn uniformly from the ranges
  // (min == max for the paper's fixed setting), paper distribution, this rule set.
  int tasksMin = 200, tasksMax = 200;
  int robotsMin = 20, robotsMax = 20;
  sim::RuleSet rules = sim::RuleSet::kPaper;
  int epochs = 100;
  int batch = 100;                 ///< missions per step
  /// Sampled missions per instance (a step flies batch / samples instances samples times
  /// each). 1: the greedy-rollout baseline; more: each mission's baseline is the mean cost
  /// of its instance's other samples (leave-one-out, Kool et al. 2019, "Buy 4 REINFORCE
  /// samples, get a baseline for free"), no baseline rollouts.
  int samples = 1;
  int instancesPerEpoch = 10000;
  double learningRate = 1e-4;
  /// The decoder's dynamic feature maps (dec.dyn_glimpse, dec.dyn_logit) and its fleet
  /// code map (dec.fleet) learn at
  /// learning_rate times this, in an Adam parameter group of their own: map columns a
  /// run gains with `init=` start at 0, and Adam moves a weight about one learning rate
  /// per step, so at a fine-tuning's rate they would take thousands of steps to matter.
  /// Fixed for a run (a resume cannot change the optimiser's groups).
  double dynamicLrScale = 1.0;
  /// Gradient accumulation: one optimiser step per `accumulate` consecutive batches (each
  /// its own task count and fleet size), on the sum of their gradients (each loss divided
  /// by `accumulate`), clipped once. With a fleet split (imitate_robots_min/max) the
  /// batches of a step alternate between the fleets inside the split and the others
  /// (inside first), so that every step sees both sides: one teacher's batches alone
  /// otherwise carry the whole network towards it, and a two-teacher distillation swings
  /// between them. A stop waits for the step to end. Fixed for a run; the batches per
  /// epoch must be a multiple.
  int accumulate = 1;
  double gradClip = 1.0;
  int baselineInstances = 1000;    ///< greedy evaluation set of the baseline test
  double baselinePValue = 0.05;
  bool warmup = false;             ///< epoch 0 with an exponential moving-average baseline
  double warmupBeta = 0.8;
  int validationInstances = 1000;  ///< fixed validation set (seeded), greedy
  uint64_t seed = 1234;
  int threads = 0;                 ///< 0 = all cores
  /// A weight file to start from instead of the random initialisation (fine-tuning). It
  /// must have the model.* architecture, except that its `actions` may differ (the run's
  /// win) and dynamic features may be gained, none -> slack -> rivals -> last -> cover (the new map columns
  /// start at 0).
  std::string init;
  /// Imitation instead of REINFORCE when set: a classical policy's name (e.g. "slack"), a
  /// network policy spec ("cam:FILE", see infer::MakeNetworkPolicyFromSpec), or "self" (self-imitation: the network's own cheapest mission of its greedy one and
  /// `imitate_samples` sampled ones, at `imitate_temperature`, is the label); the loss is
  /// the mean negative log-likelihood of the labels (see `imitate_fly`), no baseline
  /// rollouts. "deviate": the network's greedy missions that miss a reachable task are
  /// repaired by one changed decision before the missed deadlines (to a missed task or the
  /// runner-up, the `imitate_samples` of smallest margin, greedy after it) and only that
  /// decision is learnt, where it completes more tasks.
  /// The end-of-epoch baseline test and validation run as usual, so a resumed
  /// run with imitate= cleared goes on with REINFORCE from the imitating policy.
  std::string imitate;
  /// Who flies the imitation missions: the teacher (behaviour cloning) or the network,
  /// sampling (DAgger: the teacher labels the states the network reaches). Ignored by
  /// imitate=self and imitate=deviate, whose labels come from the network's own missions.
  bool imitateFlyTeacher = true;
  /// A selection set that picks policy-best.bin instead of the validation set: scenario
  /// files, comma-separated, each optionally ":R" to fly it with R robots (e.g.
  /// "sel200.jsonl:10,sel500.jsonl:20"). Every epoch flies them greedily; the epoch line
  /// gains selection_cost_I per entry and their mean, selection_cost, which decides the
  /// best policy. May be set or changed on resume (the best so far is then forgotten).
  std::string selection;
  /// A classical policy (e.g. "slack") that a selection epoch must beat: it is flown once
  /// on every selection entry, and only an epoch whose mean cost is lower on every entry,
  /// with no fewer complete missions, may become policy-best.bin (then the lowest mean of
  /// those). Needs `selection`.
  std::string selectionReference;
  /// How the epochs that beat `selection_reference` are ranked: by the mean of their
  /// selection costs ("mean": a set of larger costs, such as 5 UAVs' missed tasks, weighs
  /// most), or by their weakest win ("win": on every entry, the bootstrap probability that
  /// the epoch's mean cost on 100 missions drawn from it is lower than the reference's,
  /// sim::BootstrapWinProbability, and the epoch with the largest minimum over the
  /// entries). "win" needs selection_reference.
  bool selectionWin = false;
  int imitateSamples = 16;          ///< imitate=self: sampled missions per instance (K); deviate: deviations tried
  double imitateTemperature = 1.0;  ///< imitate=self: their softmax temperature
  /// imitate=self: label only the instances where the best mission completes more tasks
  /// than the greedy one (a rescue); the others teach nothing, and a step without a
  /// rescue leaves the weights (and the optimiser's moments) as they are.
  bool imitateRescues = false;
  /// Imitation on the larger fleets only: a step whose fleet has fewer robots than this
  /// learns with REINFORCE instead (its baseline as `samples` and `warmup` say), so that
  /// one run can imitate where the teacher is strong and improve on it elsewhere. 0: every
  /// step imitates. Needs imitate=.
  int imitateRobotsMin = 0;
  /// With it, the imitating fleets are imitate_robots_min .. this (0: no upper bound); the
  /// range must hold some of the fleets and leave some out. Needs imitate=.
  int imitateRobotsMax = 0;
  /// With imitate_robots_min/max: the steps of the fleets outside that range imitate this
  /// teacher instead of learning with REINFORCE: a classical policy's name, or a network
  /// policy spec ("cam:FILE", greedy unless the spec says otherwise), flown as
  /// `imitate_fly` says. With the file a run starts from, this anchors the fleets a
  /// fine-tuning should leave alone to the starting policy (distillation on the network's
  /// own states with imitate_fly=policy) while the others learn from `imitate`; with a
  /// network for `imitate` too, it distils two policies into one, each on its fleets.
  std::string imitateOthers;

  std::string ToText() const;
  /// Applies key=value lines (unknown keys and bad values are errors: returns the problem).
  std::string Apply(const std::string& text);
  /// "" if consistent, else the problem.
  std::string Check() const;
};

/// One line of the metrics stream (also written to DIR/metrics.jsonl as JSON).
struct Metric {
  std::string json;
};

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
