// The settings of a training run (docs/training.md): key=value text, parsing, checks.
// No torch types: the CLI, the studio and recipes read and check configs without LibTorch.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mrta/infer/config.h"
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
  /// Dynamic missions in the mixture (docs/training.md#dynamic-missions): the share of
  /// batches drawn as dynamic missions of `dynamic_generator` (0: every batch static, and
  /// the instances are exactly those of a run without these keys). CAM only.
  double dynamicShare = 0.0;
  std::string dynamicGenerator = "flood";  ///< "paper" or "flood"
  double dynamicKnown = 0.5;               ///< share of the victims known at t = 0, in [0, 1]
  double dynamicLosses = 0.0;              ///< UAVs lost per dynamic mission on average, >= 0
  /// The dynamic batches' report times move to the next whole multiple of 1/waves h (the
  /// one before where the next is later than sim::kReportLeadH before the deadline), so
  /// that a mission's known set changes at most `waves` times and the teacher-forced pass
  /// encodes each mission at most waves + 1 times (0: the generator's exact times, an
  /// encoding per report, far slower).
  int dynamicWaves = 20;
  int epochs = 100;
  int batch = 100;                 ///< missions per step
  /// Sampled missions per instance (a step flies batch / samples instances samples times
  /// each). 1: the greedy-rollout baseline; more: each mission's baseline is the mean cost
  /// of its instance's other samples (leave-one-out, Kool et al. 2019, "Buy 4 REINFORCE
  /// samples, get a baseline for free"), no baseline rollouts.
  int samples = 1;
  int instancesPerEpoch = 10000;
  double learningRate = 1e-4;
  /// The learning-rate schedule: epoch e trains at r * lr_decay^e, where r is the rate of
  /// the last `lr_steps` entry with EPOCH <= e, else learning_rate (Kool et al.'s lr_decay;
  /// 1: constant).
  double lrDecay = 1.0;
  /// Piecewise-constant steps of the rate: "EPOCH:RATE,..." in increasing epochs, e.g.
  /// "31:2e-5" (what resuming with a lower learning_rate at epoch 31 did).
  std::string lrSteps;
  /// The rate epoch e trains at (the schedule above; lr_steps must be valid).
  double LearningRateAt(int epoch) const;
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
  int threads = 0;                 ///< 0 = all cores (with several ranks on a machine, their share)
  /// Data-parallel runs (docs/training.md#many-machines): the seconds the rendezvous and
  /// any one collective may take before the ranks give up (a lost or stuck rank).
  double distTimeoutS = 300;
  /// A weight file to start from instead of the random initialisation (fine-tuning): the
  /// model.* architecture, with the exceptions InitialWeights (init_from.h) allows.
  std::string init;
  /// Imitation instead of REINFORCE when set (docs/training.md#imitation): a classical
  /// policy's name (e.g. "slack") or a network policy spec ("cam:FILE", see
  /// infer::MakeNetworkPolicyFromSpec), which labels every decision, the loss the mean
  /// negative log-likelihood of the labels (see `imitate_fly`), no baseline rollouts; or
  /// "deviate": the network's greedy missions that miss a reachable task are repaired by
  /// one changed decision before the missed deadlines (to a missed task or the runner-up,
  /// the `imitate_samples` of smallest margin, greedy after it) and only that decision is
  /// learnt, where it completes more tasks. The end-of-epoch baseline test and validation
  /// run as usual, so a resumed run with imitate= cleared goes on with REINFORCE.
  std::string imitate;
  /// Who flies the imitation missions: the teacher (behaviour cloning) or the network,
  /// sampling (DAgger: the teacher labels the states the network reaches). Ignored by
  /// imitate=deviate, whose labels come from the network's own missions.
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
  int imitateSamples = 16;          ///< imitate=deviate: the deviations tried per mission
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
  /// True for the keys a resumed run may change (those that change neither its instances
  /// nor its architecture), and their list for messages.
  static bool ResumableKey(const std::string& key);
  static std::string ResumableKeys();
};

/// One entry of `selection`: a scenario file, flown with `robots` robots (0: its own
/// fleet; -1: the text after ':' is not a robot count).
struct SelectionEntry {
  std::string path;
  int robots = 0;
};

/// The entries of a `selection` value ("a.jsonl:10,b.jsonl"), unchecked (Check() checks).
std::vector<SelectionEntry> ParseSelection(const std::string& text);

/// True if a fleet of `robots` is inside the imitation split (imitate_robots_min/max).
bool InSplit(const TrainConfig& c, int robots);

/// The threads a run uses: `threads`, or every core when it is 0.
int ThreadsOf(const TrainConfig& c);

}  // namespace mrta::train
