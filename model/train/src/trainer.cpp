// REINFORCE with a greedy-rollout baseline on CPU (see trainer.h for the loop).
#include "mrta/train/trainer.h"

#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <numeric>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <thread>

#include <unistd.h>

#include "mrta/infer/blas.h"
#include "mrta/infer/features.h"
#include "mrta/infer/network.h"
#include "mrta/infer/policy.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/policy.h"
#include "mrta/sim/rng.h"
#include "nets.h"
#include "rollout.h"

namespace mrta::train {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------
// The run

namespace {

/// A teacher for imitation: a classical policy by name, or a network policy spec.
/// Throws (std::invalid_argument, infer::WeightError) for a bad spec or file.
std::unique_ptr<sim::Policy> MakeTeacher(const std::string& spec) {
  if (std::unique_ptr<sim::Policy> classical = sim::MakeClassicalPolicy(spec)) return classical;
  if (std::unique_ptr<sim::Policy> network = infer::MakeNetworkPolicyFromSpec(spec)) return network;
  throw std::invalid_argument("no teacher");
}

using ProblemList = std::vector<std::shared_ptr<const sim::Problem>>;

/// Instances of one batch: task count and fleet size drawn from the ranges, then the
/// paper distribution; everything a function of (seed, stream) so that a resumed run
/// sees the same instances. side 1 / 0 draws the fleet among those inside / outside the
/// imitation split only (accumulate).
ProblemList MakeProblems(const TrainConfig& c, uint64_t stream, int count, int side = -1) {
  sim::Rng rng = sim::Rng::ForStream(c.seed, stream);
  sim::GeneratorSpec spec;
  spec.generator = "paper";
  spec.tasks = c.tasksMin + static_cast<int>(rng.Below(static_cast<uint64_t>(c.tasksMax - c.tasksMin + 1)));
  if (side < 0) {
    spec.fleet.robots = c.robotsMin + static_cast<int>(rng.Below(static_cast<uint64_t>(c.robotsMax - c.robotsMin + 1)));
  } else {
    std::vector<int> fleets;  // Check(): the split leaves fleets on both sides
    for (int r = c.robotsMin; r <= c.robotsMax; ++r) {
      if (InSplit(c, r) == (side == 1)) fleets.push_back(r);
    }
    spec.fleet.robots = fleets.at(rng.Below(fleets.size()));
  }
  spec.count = count;
  spec.seed = rng.Bits();
  ProblemList out;
  for (sim::Scenario& s : sim::Generate(spec)) out.push_back(std::make_shared<const sim::Problem>(std::move(s), c.rules));
  return out;
}

/// Streams of MakeProblems: batches, baseline sets and the validation set never collide.
uint64_t BatchStream(int epoch, int batch) { return (uint64_t{1} << 40) + uint64_t(epoch) * 100000 + batch; }
uint64_t BaselineStream(int generation, int part) { return (uint64_t{2} << 40) + uint64_t(generation) * 100000 + part; }
uint64_t ValidationStream(int part) { return (uint64_t{3} << 40) + part; }

/// Instances split into batch-sized groups (each its own task count and fleet size).
std::vector<ProblemList> MakeSet(const TrainConfig& c, int count, const std::function<uint64_t(int)>& stream) {
  std::vector<ProblemList> out;
  for (int part = 0; count > 0; ++part) {
    const int n = std::min(count, c.batch);
    out.push_back(MakeProblems(c, stream(part), n));
    count -= n;
  }
  return out;
}

/// Greedy costs over `set`; optionally the completion (%) and the missions with every task
/// completed (counted as sim::Summary's fullyCompleted).
std::vector<double> GreedyCosts(const infer::Network& net, const std::vector<ProblemList>& set, int threads,
                                double* completion = nullptr, int* completeMissions = nullptr) {
  std::vector<double> costs;
  double done = 0, total = 0;
  int complete = 0;
  for (const ProblemList& part : set) {
    const RolloutBatch r = Rollout(net, part, false, 0, threads, false);
    costs.insert(costs.end(), r.cost.begin(), r.cost.end());
    for (size_t i = 0; i < part.size(); ++i) {
      done += r.completed[i], total += part[i]->NumTasks();
      complete += r.completed[i] == part[i]->NumTasks();
    }
  }
  if (completion) *completion = 100.0 * done / total;
  if (completeMissions) *completeMissions = complete;
  return costs;
}

double Seconds(Clock::time_point from, Clock::time_point to) { return std::chrono::duration<double>(to - from).count(); }

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

// selection_rule=win: a test set's missions per bootstrap draw (the authors' sets hold 100
// scenarios); the draws are sim::kWinResamples.
constexpr int kSelectionWinSize = 100;

/// One-sided paired t-test of "candidate < baseline": the p-value.
double PairedPValue(const std::vector<double>& candidate, const std::vector<double>& baseline) {
  const double t = sim::PairedT(candidate, baseline);
  if (std::isinf(t) || candidate == baseline) return t < 0 ? 0.0 : 1.0;  // a constant difference (or none)
  return boost::math::cdf(boost::math::students_t(static_cast<double>(candidate.size() - 1)), t);
}

torch::Tensor FloatTensor(const std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32);
}
torch::Tensor LongTensor(const std::vector<int64_t>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<int64_t*>(v.data()), shape, torch::kInt64);
}
torch::Tensor BoolTensor(const std::vector<uint8_t>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<uint8_t*>(v.data()), shape, torch::kUInt8).to(torch::kBool);
}

}  // namespace

struct Trainer::Impl {
  TrainConfig cfg;
  std::string dir;
  PolicyNet net{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer;
  infer::WeightFile baseline;
  int baselineGeneration = 0;  // which baseline set (redrawn after each replacement)
  // The baseline's greedy costs on its set, kept while neither changes (as Kool's
  // RolloutBaseline keeps bl_vals): greedy missions are deterministic, so the baseline test
  // of an epoch after one without a replacement flies only the candidate. Not saved: a
  // resumed run flies them again, to the same values.
  std::vector<double> baselineTestCosts;
  int baselineTestGeneration = -1;
  int epoch = 0, batchInEpoch = 0;
  bool stepLearned = false;  // accumulate: a batch of the current optimiser step has gradients
  int64_t step = 0;
  double bestValidation = std::numeric_limits<double>::infinity();
  // The best selection key so far, lower is better: the mean selection cost, or with
  // selection_rule=win minus the smallest win probability.
  double bestSelection = std::numeric_limits<double>::infinity();
  std::vector<std::vector<ProblemList>> selectionSets;  // per `selection` entry, batch-sized parts
  // selection_reference: its mean cost, complete missions and costs per entry (flown once).
  std::vector<double> referenceCosts;
  std::vector<int> referenceMissions;
  std::vector<std::vector<double>> referenceMissionCosts;
  /// Imitation teachers by spec (imitate, imitate_others), made once: a network teacher
  /// reads its file.
  std::map<std::string, std::unique_ptr<sim::Policy>> teachers;
  const sim::Policy* TeacherFor(const std::string& spec) {
    std::unique_ptr<sim::Policy>& t = teachers[spec];
    if (!t) t = MakeTeacher(spec);
    return t.get();
  }
  double ema = 0.0;
  bool emaReady = false;
  // Timing of the current epoch (seconds), for the epoch metric and BenchEpoch.
  double tSample = 0, tBaseline = 0, tForwardBackward = 0, tOptimizer = 0, tBaselineTest = 0;

  int Threads() const { return ThreadsOf(cfg); }
  void Setup();
  /// The configured learning rate on Adam's groups (the second, dynamic_lr_scale's maps, scaled).
  void SetLearningRates();
  /// This epoch's learning rate (TrainConfig::LearningRateAt).
  double LearningRate() const { return cfg.LearningRateAt(epoch); }
  void LoadSelection();
  void Step(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric);
  void EndEpoch(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric);
  void Save() const;
  void Load();
  void Emit(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric, const Metric& metric) {
    metrics << metric.json << "\n";
    metrics.flush();
    if (onMetric) onMetric(metric);
  }
};

void Trainer::Impl::SetLearningRates() {
  // Group 0: every parameter (or, with dynamic_lr_scale, all but the maps of group 1).
  std::vector<torch::optim::OptimizerParamGroup>& groups = optimizer->param_groups();
  for (size_t g = 0; g < groups.size(); ++g) {
    static_cast<torch::optim::AdamOptions&>(groups[g].options()).lr(LearningRate() * (g == 0 ? 1.0 : cfg.dynamicLrScale));
  }
}

void Trainer::Impl::Setup() {
  // Keep freed large blocks instead of returning them to the OS and faulting them in
  // again at every step (spec/toolchain.md: a backward pass 2.7 s -> 0.8 s).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  torch::set_num_threads(Threads());
  infer::SingleThreadedBlas();
  net = PolicyNet(cfg.model);
  if (cfg.dynamicLrScale == 1.0) {
    optimizer = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(cfg.learningRate));
  } else {
    // Two groups: everything else, then the dynamic and fleet maps (rates: SetLearningRates).
    std::vector<torch::Tensor> rest, dynamic;
    for (const auto& p : net->named_parameters()) {
      (p.key().rfind("dec.dyn_", 0) == 0 || p.key().rfind("dec.fleet.", 0) == 0 ? dynamic : rest).push_back(p.value());
    }
    std::vector<torch::optim::OptimizerParamGroup> groups;
    groups.emplace_back(rest, std::make_unique<torch::optim::AdamOptions>(cfg.learningRate));
    groups.emplace_back(dynamic, std::make_unique<torch::optim::AdamOptions>(cfg.learningRate));
    optimizer = std::make_unique<torch::optim::Adam>(std::move(groups), torch::optim::AdamOptions(cfg.learningRate));
  }
  SetLearningRates();
  LoadSelection();
  // The teachers now, so that a bad file or option stops the run before its first step.
  teachers.clear();
  for (const auto& [key, spec] : {std::pair{"imitate", &cfg.imitate}, std::pair{"imitate_others", &cfg.imitateOthers}}) {
    if (spec->empty() || *spec == "self" || *spec == "deviate") continue;
    try {
      TeacherFor(*spec);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("train config: ") + key + "=" + *spec + ": " + e.what());
    }
  }
}

void Trainer::Impl::LoadSelection() {
  selectionSets.clear();
  for (const SelectionEntry& e : ParseSelection(cfg.selection)) {
    io::ScenarioFile file;
    try {
      file = io::LoadScenarios(e.path);
    } catch (const io::InputError& err) {
      throw std::invalid_argument(std::string("selection: ") + err.what());  // names the file and line
    }
    if (file.scenarios.empty()) throw std::invalid_argument("selection " + e.path + ": no scenarios");
    std::vector<ProblemList> parts;
    for (sim::Scenario& s : file.scenarios) {
      if (e.robots > 0) s.fleet.robots = e.robots;
      if (cfg.model.context == infer::ContextKind::kPaper && s.fleet.robots != cfg.model.robots) {
        throw std::invalid_argument("selection " + e.path + ": scenario '" + s.name + "' has " +
                                    std::to_string(s.fleet.robots) + " robots; this paper-context model flies " +
                                    std::to_string(cfg.model.robots) + " (add :" + std::to_string(cfg.model.robots) +
                                    " to the entry)");
      }
      auto p = std::make_shared<const sim::Problem>(std::move(s), cfg.rules);
      // A part flies together: same task count and fleet size, at most a batch.
      const bool fits = !parts.empty() && static_cast<int>(parts.back().size()) < cfg.batch &&
                        parts.back()[0]->NumNodes() == p->NumNodes() && parts.back()[0]->NumRobots() == p->NumRobots();
      if (!fits) parts.emplace_back();
      parts.back().push_back(std::move(p));
    }
    selectionSets.push_back(std::move(parts));
  }
  referenceCosts.clear();
  referenceMissions.clear();
  referenceMissionCosts.clear();
  if (cfg.selectionReference.empty()) return;
  const std::unique_ptr<sim::Policy> reference = sim::MakeClassicalPolicy(cfg.selectionReference);
  for (const std::vector<ProblemList>& set : selectionSets) {
    ProblemList all;
    for (const ProblemList& part : set) all.insert(all.end(), part.begin(), part.end());
    const std::vector<sim::MissionRecord> records = sim::EvaluatePolicy(all, *reference, 1, Threads(), false);
    const sim::Summary flown = sim::Summarize(records);
    referenceCosts.push_back(flown.meanCost);
    referenceMissions.push_back(flown.fullyCompleted);
    std::vector<double> costs;
    for (const sim::MissionRecord& r : records) costs.push_back(r.outcome.cost);
    referenceMissionCosts.push_back(std::move(costs));
  }
}

void Trainer::Impl::Step(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric) {
  const auto t0 = Clock::now();
  // batch / samples instances, each flown `samples` times (consecutive missions).
  const int per = cfg.samples;
  // accumulate > 1: this batch's place in the optimiser step; with a fleet split the
  // places alternate between the split's fleets and the others.
  const int slot = batchInEpoch % cfg.accumulate;
  const bool alternate = cfg.accumulate > 1 && (cfg.imitateRobotsMin > 0 || cfg.imitateRobotsMax > 0);
  if (slot == 0) {
    optimizer->zero_grad();
    stepLearned = false;
  }
  ProblemList problems =
      MakeProblems(cfg, BatchStream(epoch, batchInEpoch), cfg.batch / per, alternate ? (slot % 2 == 0 ? 1 : 0) : -1);
  // Imitation (with imitate_robots_min/max, on the fleets in that range only; the others
  // imitate imitate_others when it is set) or REINFORCE.
  const int fleet = problems[0]->NumRobots();
  const bool inRange = InSplit(cfg, fleet);
  const bool others = !inRange && !cfg.imitateOthers.empty();
  const bool imitating = (!cfg.imitate.empty() && inRange) || others;
  const std::string& teacherSpec = others ? cfg.imitateOthers : cfg.imitate;
  const bool self = imitating && teacherSpec == "self";
  const bool deviate = imitating && teacherSpec == "deviate";
  const bool rescues = imitating && !others && cfg.imitateRescues;
  // Copies of an instance fly differently only when sampled: not for deviations (a
  // deterministic search) nor for a teacher that flies its own missions (a classical
  // policy or a network; a sampling network teacher is flown once per instance as well).
  const bool sameCopies = deviate || (imitating && !self && cfg.imitateFlyTeacher);
  if (per > 1 && !sameCopies) {
    ProblemList copies;
    for (const auto& p : problems) copies.insert(copies.end(), per, p);
    problems.swap(copies);
  }
  const int b = static_cast<int>(problems.size());
  const int nodes = problems[0]->NumNodes();

  // Sampled rollouts: the encoder in LibTorch (training mode, as differentiated below),
  // the decoder on the Eigen snapshot of the current weights.
  net->train();
  const infer::Network current(net->ToWeights());
  const EncoderInputs inputs = MakeEncoderInputs(cfg.model, problems);
  const int k = inputs.neighbours;
  const torch::Tensor nodesT = FloatTensor(inputs.nodeFeatures, {b, nodes, 3});
  const torch::Tensor nbT = k > 0 ? LongTensor(inputs.neighbourIds, {b, nodes - 1, k}) : torch::Tensor();
  // An imitating step may teach nothing (no rescue, no repair, no label inside the action
  // set); then batch normalisation's running statistics (buffers, saved with the weights)
  // are put back as well, so that such a step changes nothing.
  std::vector<torch::Tensor> savedBuffers;
  if (imitating) {
    for (const torch::Tensor& buffer : net->buffers()) savedBuffers.push_back(buffer.detach().clone());
  }
  // One encoder pass per step, with autograd: the rollouts fly on its values and the
  // teacher-forced pass below differentiates through the same graph (batch
  // normalisation sees the batch once, as in the authors' code).
  const torch::Tensor h = net->Encode(nodesT, nbT);
  std::vector<float> embeddings;
  {
    const torch::Tensor hc = h.detach().contiguous();
    embeddings.assign(hc.data_ptr<float>(), hc.data_ptr<float>() + hc.numel());
  }
  const uint64_t sampleSeed = sim::Rng::ForStream(cfg.seed, BatchStream(epoch, batchInEpoch)).Bits();
  const sim::Policy* teacher = imitating && !self && !deviate ? TeacherFor(teacherSpec) : nullptr;
  RolloutBatch r;
  try {
    r = Rollout(current, problems, true, sampleSeed, Threads(), true, embeddings.data(), /*skipForced=*/true,
                Teacher{teacher, cfg.imitateFlyTeacher, self ? cfg.imitateSamples : 0, cfg.imitateTemperature, rescues,
                        deviate ? cfg.imitateSamples : 0});  // Check(): rescues only with imitate=self
  } catch (const std::exception& e) {
    if (!teacher) throw;
    throw std::invalid_argument(std::string("train: teacher ") + (others ? "imitate_others=" : "imitate=") +
                                teacherSpec + " on " + std::to_string(nodes - 1) + " tasks, " +
                                std::to_string(fleet) + " robots: " + e.what());
  }
  const auto t1 = Clock::now();

  // Baseline: the frozen policy's greedy cost, the instance's other samples (samples > 1),
  // or during warm-up an exponential average (none when imitating).
  std::vector<double> base(b, std::numeric_limits<double>::quiet_NaN());
  const bool warm = cfg.warmup && epoch == 0;
  if (imitating) {
    // none: the loss is the labels' likelihood
  } else if (per > 1) {
    // Leave-one-out: the mean cost of the same instance's other sampled missions.
    for (int i = 0; i < b; i += per) {
      double sum = 0;
      for (int s = 0; s < per; ++s) sum += r.cost[i + s];
      for (int s = 0; s < per; ++s) base[i + s] = (sum - r.cost[i + s]) / (per - 1);
    }
  } else if (warm) {
    const double mean = Mean(r.cost);
    ema = emaReady ? cfg.warmupBeta * ema + (1 - cfg.warmupBeta) * mean : mean;
    emaReady = true;
    std::fill(base.begin(), base.end(), ema);
  } else {
    const infer::Network frozen(baseline);
    base = Rollout(frozen, problems, false, 0, Threads(), false).cost;
  }
  const auto t2 = Clock::now();

  // Nothing to learn (imitating with no recorded label, e.g. no rescue in the batch): no
  // pass and no step, so that Adam's moments do not carry the weights on with stale gradients.
  const bool learn = !imitating || r.taught > 0;
  if (!learn && !savedBuffers.empty()) {
    torch::NoGradGuard noGrad;
    const std::vector<torch::Tensor> buffers = net->buffers();
    for (size_t i = 0; i < buffers.size(); ++i) buffers[i].copy_(savedBuffers[i]);
  }
  auto t3 = t2, t4 = t2;
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();  // logged as null
  double loss = kNone, gradNorm = kNone, entropy = kNone;
  if (learn) {
    // Teacher-forced pass: every sampled decision's log-probability, with autograd.
    const int t = r.steps;
    DecisionBatch d;
    d.current = LongTensor(r.current, {b, t});
    d.own = FloatTensor(r.own, {b, t, infer::kOwnFeatures});
    d.robots = FloatTensor(r.robots, {b, t, r.robotsWidth});
    if (cfg.model.context == infer::ContextKind::kPooled) {
      d.others = FloatTensor(r.otherFeatures, {b, t, r.others, infer::kOtherFeatures});
      d.othersMask = torch::ones({b, t, r.others}, torch::kBool);
    }
    d.feasible = BoolTensor(r.feasible, {b, t, nodes});
    auto flags = [&](const std::vector<uint8_t>& v) {
      return torch::from_blob(const_cast<uint8_t*>(v.data()), {b, t, nodes}, torch::kUInt8).to(torch::kFloat32);
    };
    const int dynamicFeatures = infer::DynamicFeatureCount(cfg.model.dynamic);
    if (dynamicFeatures >= 3) d.rivals = flags(r.rivals);
    if (dynamicFeatures >= 4) d.last = flags(r.last);
    if (dynamicFeatures >= 5) d.cover = CoverTensor(r.cover, {b, t, nodes});
    if (cfg.model.fleet == infer::FleetCode::kHat) d.fleet = FleetTensor(fleet, b, t);
    const torch::Tensor actions = LongTensor(r.actions, {b, t});
    const torch::Tensor valid = BoolTensor(r.valid, {b, t}).to(torch::kFloat32);
    const Precomputed pre = net->Precompute(h, nodesT);
    const torch::Tensor logp = net->LogProbs(pre, d);                         // [B, T, N+1]
    const torch::Tensor chosen = logp.gather(2, actions.unsqueeze(-1)).squeeze(-1) * valid;
    const torch::Tensor likelihood = chosen.sum(1);                           // [B]
    torch::Tensor lossT;
    if (imitating) {
      // Mean negative log-likelihood of the teacher's choices over the recorded decisions.
      lossT = -chosen.sum() / std::max<int64_t>(1, r.taught);
    } else {
      std::vector<double> advantageV(b);
      for (int i = 0; i < b; ++i) advantageV[i] = r.cost[i] - base[i];
      const torch::Tensor advantage = torch::tensor(advantageV, torch::kFloat64).to(torch::kFloat32);
      lossT = (advantage * likelihood).mean();
    }
    (cfg.accumulate > 1 ? lossT / cfg.accumulate : lossT).backward();  // summed over the step's batches
    loss = lossT.item<double>();
    stepLearned = true;
    t3 = Clock::now();
    {
      torch::NoGradGuard noGrad;
      const torch::Tensor p = logp.exp();
      const torch::Tensor plogp = torch::where(d.feasible, p * logp, torch::zeros_like(p)).sum(-1);  // [B, T]
      // Mean over every decision; the forced ones (not recorded) have entropy 0.
      const double all = std::accumulate(r.decisions.begin(), r.decisions.end(), 0.0) - r.unlabelledDecisions;
      entropy = -(plogp * valid).sum().item<double>() / std::max(1.0, all);
    }
  }
  // The optimiser steps after the last batch of its group, if any of them taught something.
  t4 = t3;
  if (slot == cfg.accumulate - 1 && stepLearned) {
    const auto tStep = Clock::now();
    gradNorm = torch::nn::utils::clip_grad_norm_(net->parameters(), cfg.gradClip);
    optimizer->step();
    t4 = t3 + (Clock::now() - tStep);
  }
  tSample += Seconds(t0, t1);
  tBaseline += Seconds(t1, t2);
  tForwardBackward += Seconds(t2, t3);
  tOptimizer += Seconds(t3, t4);
  const double stepTime = Seconds(t0, Clock::now());
  ++step;
  ++batchInEpoch;
  StepMetrics m;
  m.epoch = epoch;
  m.step = step;
  m.batch = batchInEpoch;
  m.tasks = nodes - 1;
  m.robots = problems[0]->NumRobots();
  m.cost = Mean(r.cost);
  m.baselineCost = Mean(base);
  m.loss = loss;
  m.gradNorm = gradNorm;
  m.gradNormClipped = std::min(gradNorm, cfg.gradClip);
  m.learningRate = LearningRate();
  m.entropy = entropy;
  m.instancesPerS = b / stepTime;
  if (imitating && r.taught > 0) m.imitationAccuracy = static_cast<double>(r.agreed) / r.taught;
  if (imitating) m.imitationMissions = static_cast<double>(r.labelledMissions);
  Emit(metrics, onMetric, MakeMetric(m));
}

void Trainer::Impl::EndEpoch(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric) {
  const auto t0 = Clock::now();
  const infer::Network current(net->ToWeights());
  // Baseline test: candidate vs baseline, greedy, on the baseline's instance set.
  const std::vector<ProblemList> set =
      MakeSet(cfg, cfg.baselineInstances, [&](int part) { return BaselineStream(baselineGeneration, part); });
  const std::vector<double> cand = GreedyCosts(current, set, Threads());
  const bool warm = cfg.warmup && epoch == 0;
  double p = 1.0, baseMean = std::numeric_limits<double>::quiet_NaN();
  bool replaced = false;
  if (warm) {
    replaced = true;  // the warm-up epoch ends with the first rollout baseline
  } else {
    if (baselineTestGeneration != baselineGeneration) {
      baselineTestCosts = GreedyCosts(infer::Network(baseline), set, Threads());
      baselineTestGeneration = baselineGeneration;
    }
    const std::vector<double>& base = baselineTestCosts;
    baseMean = Mean(base);
    p = PairedPValue(cand, base);
    replaced = Mean(cand) < baseMean && p < cfg.baselinePValue;
  }
  if (replaced) {
    baseline = net->ToWeights();
    ++baselineGeneration;
  }
  tBaselineTest = std::chrono::duration<double>(Clock::now() - t0).count();

  // Validation on a fixed set; the best policy is exported.
  double completion = 0;
  const std::vector<ProblemList> val = MakeSet(cfg, cfg.validationInstances, ValidationStream);
  const double valCost = Mean(GreedyCosts(current, val, Threads(), &completion));
  const bool improved = valCost < bestValidation;
  if (improved) bestValidation = valCost;
  // With a selection set, its mean cost decides the best policy instead.
  // With selection_reference, only an epoch that beats the reference on every entry: a
  // lower mean cost and no fewer complete missions.
  // With selection_rule=win, the ranking is the weakest win instead: the smallest over the
  // entries of the bootstrap probability of a lower mean cost than the reference's on
  // kSelectionWinSize missions (the same draws every epoch: a fixed seed).
  std::vector<double> selection, winProbability;
  std::vector<int> missions;
  for (size_t i = 0; i < selectionSets.size(); ++i) {
    int complete = 0;
    const std::vector<double> costs = GreedyCosts(current, selectionSets[i], Threads(), nullptr, &complete);
    selection.push_back(Mean(costs));
    missions.push_back(complete);
    if (i < referenceMissionCosts.size()) {
      winProbability.push_back(
          sim::BootstrapWinProbability(referenceMissionCosts[i], costs, kSelectionWinSize, sim::kWinResamples, 1));
    }
  }
  bool beatsReference = true;
  for (size_t i = 0; i < referenceCosts.size(); ++i) {
    beatsReference = beatsReference && selection[i] < referenceCosts[i] && missions[i] >= referenceMissions[i];
  }
  const double selectionCost = selection.empty() ? std::numeric_limits<double>::quiet_NaN() : Mean(selection);
  const double minWin = winProbability.empty() ? std::numeric_limits<double>::quiet_NaN()
                                               : *std::min_element(winProbability.begin(), winProbability.end());
  const double selectionKey = cfg.selectionWin ? -minWin : selectionCost;
  const bool best = selection.empty() ? improved : beatsReference && selectionKey < bestSelection;
  if (!selection.empty() && best) bestSelection = selectionKey;
  if (best) current.weights().Write(dir + "/policy-best.bin");
  current.weights().Write(dir + "/policy-last.bin");
  EpochMetrics m;
  m.epoch = epoch;
  m.step = step;
  m.candidateCost = Mean(cand);
  m.baselineCost = baseMean;
  m.pValue = p;
  m.baselineReplaced = replaced;
  m.validationCost = valCost;
  m.validationCompletion = completion;
  m.bestValidationCost = bestValidation;
  m.policyBest = best;
  m.timeSamplingS = tSample;
  m.timeBaselineS = tBaseline;
  m.timeForwardBackwardS = tForwardBackward;
  m.timeOptimizerS = tOptimizer;
  m.timeBaselineTestS = tBaselineTest;
  m.selectionCost = selectionCost;
  m.selectionWin = cfg.selectionWin;
  m.selectionMinWin = minWin;
  m.bestSelection = cfg.selectionWin ? -bestSelection : bestSelection;
  m.hasReference = !referenceCosts.empty();
  m.beatsReference = beatsReference;
  for (size_t i = 0; i < selection.size(); ++i) {
    SelectionMetrics e;
    e.cost = selection[i];
    e.missions = missions[i];
    if (m.hasReference) {
      e.referenceCost = referenceCosts[i];
      e.referenceMissions = referenceMissions[i];
      e.win = winProbability[i];
    }
    m.selection.push_back(e);
  }
  Emit(metrics, onMetric, MakeMetric(m));
  ++epoch;
  batchInEpoch = 0;
  if (cfg.lrDecay != 1.0 || !cfg.lrSteps.empty()) SetLearningRates();
  tSample = tBaseline = tForwardBackward = tOptimizer = 0;
}

void Trainer::Impl::Save() const {
  // One archive: weights and batch-norm statistics, Adam's state, the baseline policy,
  // the counters. Serialised in memory, then written atomically.
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive model, adam;
  net->save(model);
  optimizer->save(adam);
  archive.write("model", model);
  archive.write("adam", adam);
  const std::string bl = baseline.Serialize();
  archive.write("baseline", torch::from_blob(const_cast<char*>(bl.data()), {static_cast<int64_t>(bl.size())}, torch::kUInt8).clone());
  archive.write("counters", torch::tensor({int64_t(epoch), int64_t(batchInEpoch), step, int64_t(baselineGeneration),
                                           int64_t(emaReady)}));
  archive.write("reals", torch::tensor({bestValidation, ema, bestSelection}, torch::kFloat64));
  std::ostringstream bytes;
  archive.save_to(bytes);
  sim::WriteFileAtomic(dir + "/checkpoint.bin", bytes.str());
}

void Trainer::Impl::Load() {
  torch::serialize::InputArchive archive, model, adam;
  std::istringstream bytes(sim::ReadWholeFile(dir + "/checkpoint.bin"));
  archive.load_from(bytes);
  archive.read("model", model);
  archive.read("adam", adam);
  net->load(model);
  optimizer->load(adam);
  torch::Tensor bl, counters, reals;
  archive.read("baseline", bl);
  archive.read("counters", counters);
  archive.read("reals", reals);
  baseline = infer::WeightFile::Parse(std::string(reinterpret_cast<const char*>(bl.data_ptr<uint8_t>()), bl.numel()),
                                      dir + "/checkpoint.bin (baseline)");
  epoch = static_cast<int>(counters[0].item<int64_t>());
  batchInEpoch = static_cast<int>(counters[1].item<int64_t>());
  step = counters[2].item<int64_t>();
  baselineGeneration = static_cast<int>(counters[3].item<int64_t>());
  emaReady = counters[4].item<int64_t>() != 0;
  bestValidation = reals[0].item<double>();
  ema = reals[1].item<double>();
  // Checkpoints before `selection` existed hold two reals.
  bestSelection = reals.numel() > 2 ? reals[2].item<double>() : std::numeric_limits<double>::infinity();
}

Trainer::Trainer() : m_impl(std::make_unique<Impl>()) {}

Trainer::Trainer(const TrainConfig& config, const std::string& dir) : Trainer() {
  const std::string problem = config.Check();
  if (!problem.empty()) throw std::invalid_argument("train config: " + problem);
  // A directory this call creates is removed again if the run cannot start (a bad init
  // file, a missing selection file), so that a failed --out leaves nothing behind.
  const bool created = fs::create_directories(dir);
  Impl& m = *m_impl;
  try {
    if (fs::exists(dir + "/checkpoint.bin")) {
      throw std::invalid_argument(dir + " already holds a run (use --resume " + dir + ")");
    }
    m.cfg = config;
    m.dir = dir;
    m.Setup();
    torch::manual_seed(config.seed);
    KoolInit(*m.net);
    if (!config.init.empty()) {
      // Fine-tuning: the file's tensors; a decoder gaining dynamic features starts with
      // their maps at zero, so that it first decides exactly as the file's policy.
      const infer::WeightFile from = infer::WeightFile::Read(config.init);
      infer::ModelConfig same = from.config;
      same.actions = config.model.actions;
      same.dynamic = config.model.dynamic;
      // A fleet code may be gained (its map starts at zero), never lost.
      const bool gainsFleet = from.config.fleet == infer::FleetCode::kNone && config.model.fleet != infer::FleetCode::kNone;
      if (gainsFleet) same.fleet = config.model.fleet;
      // A paper context (one fleet size) may become a pooled one (any fleet size), not back.
      const bool toPooled =
          from.config.context == infer::ContextKind::kPaper && config.model.context == infer::ContextKind::kPooled;
      if (toPooled) {
        same.context = config.model.context;
        same.robots = config.model.robots;
      }
      // Dynamic features may be gained (none -> slack -> rivals -> last -> cover), never lost.
      if (same.ToText() != config.model.ToText() ||
          infer::DynamicFeatureCount(from.config.dynamic) > infer::DynamicFeatureCount(config.model.dynamic)) {
        throw std::invalid_argument("train config: init=" + config.init + " has another architecture:\n" +
                                    from.config.ToText() + "the run's model.* is:\n" + config.model.ToText());
      }
      // The dynamic maps gain their new columns and a gained fleet code its map at zero
      // (infer::WidenDynamic), so that only a paper context becoming pooled still differs
      // from the run's architecture. (A paper context has no fleet code: toPooled widens
      // the context below, and its fleet map starts at zero here.)
      const infer::WeightFile wide = infer::WidenDynamic(from, config.model.dynamic, toPooled ? from.config.fleet : same.fleet);
      infer::WeightFile w = m.net->ToWeights();
      for (auto& [name, tensor] : w.tensors) {
        const auto it = wide.tensors.find(name);
        if (it == wide.tensors.end() && name == "dec.fleet.weight") {
          std::fill(tensor.data.begin(), tensor.data.end(), 0.0f);  // paper -> pooled with a fleet code
          continue;
        }
        if (it == wide.tensors.end()) {
          // A pooled context's map of the other robots (toPooled) keeps its random start:
          // after a ReLU, zero weights and bias would never receive a gradient. Its output
          // enters through dec.ctx's new columns, which start at zero instead.
          continue;
        }
        if (toPooled && name == "dec.ctx.weight") {
          // [D, own | h[current] | ...]: the own state and the current node's embedding
          // kept; the paper context's fixed-fleet columns dropped, the pooled ones at zero.
          const int64_t rows = tensor.shape[0], cols = tensor.shape[1], srcCols = it->second.shape[1];
          const int64_t keep = infer::kOwnFeatures + config.model.embed;
          std::fill(tensor.data.begin(), tensor.data.end(), 0.0f);
          for (int64_t r = 0; r < rows; ++r) {
            std::copy_n(it->second.data.begin() + r * srcCols, keep, tensor.data.begin() + r * cols);
          }
        } else {
          tensor = it->second;
        }
      }
      m.net->LoadWeights(w);
    }
    m.baseline = m.net->ToWeights();
  } catch (...) {
    std::error_code ec;
    if (created && fs::is_empty(dir, ec)) fs::remove(dir, ec);
    throw;
  }
  sim::WriteFileAtomic(dir + "/config.txt", config.ToText());
  std::ofstream(dir + "/metrics.jsonl", std::ios::trunc);
  m.Save();
}

std::unique_ptr<Trainer> Trainer::Resume(const std::string& dir, const std::string& overrides) {
  std::unique_ptr<Trainer> t(new Trainer());
  Impl& m = *t->m_impl;
  m.dir = dir;
  const std::string problem = m.cfg.Apply(sim::ReadWholeFile(dir + "/config.txt"));
  if (!problem.empty()) throw std::invalid_argument(dir + "/config.txt: " + problem);
  bool newSelection = false;  // a selection set given now starts its own record
  if (!overrides.empty()) {
    bool newImitate = false, newRescues = false, newRobotsMin = false, newRobotsMax = false, newOthers = false;
    // Only what does not change the run's instances or architecture may change.
    std::istringstream in(overrides);
    for (std::string line; std::getline(in, line);) {
      if (line.empty()) continue;
      const std::string key = line.substr(0, line.find('='));
      newSelection = newSelection || key == "selection" || key == "selection_reference" || key == "selection_rule";
      newImitate = newImitate || key == "imitate";
      newRescues = newRescues || key == "imitate_rescues";
      newRobotsMin = newRobotsMin || key == "imitate_robots_min";
      newOthers = newOthers || key == "imitate_others";
      newRobotsMax = newRobotsMax || key == "imitate_robots_max";
      if (key != "learning_rate" && key != "lr_decay" && key != "lr_steps" && key != "epochs" && key != "threads" && key != "imitate" && key != "imitate_fly" &&
          key != "imitate_samples" && key != "imitate_temperature" && key != "imitate_rescues" &&
          key != "imitate_robots_min" && key != "imitate_robots_max" && key != "imitate_others" && key != "selection" && key != "selection_reference" &&
          key != "selection_rule") {
        throw std::invalid_argument(
            "--set " + key +
            ": a resumed run can change only learning_rate, lr_decay, lr_steps, epochs, threads, the selection keys and the imitate_* keys");
      }
    }
    // A new imitate= ends rescue-only labelling and the fleet split (with its teacher of
    // the smaller fleets) unless they are given too.
    const std::string reset = std::string(newImitate && !newRescues ? "imitate_rescues=0\n" : "") +
                              (newImitate && !newRobotsMin ? "imitate_robots_min=0\n" : "") +
                              (newImitate && !newRobotsMax ? "imitate_robots_max=0\n" : "") +
                              (newImitate && !newRobotsMin && !newRobotsMax && !newOthers ? "imitate_others=\n" : "");
    const std::string bad = m.cfg.Apply(reset + overrides);
    if (!bad.empty()) throw std::invalid_argument("--set: " + bad);
    const std::string inconsistent = m.cfg.Check();
    if (!inconsistent.empty()) throw std::invalid_argument("--set: " + inconsistent);
  }
  m.Setup();
  m.Load();
  if (newSelection) m.bestSelection = std::numeric_limits<double>::infinity();
  // The configured learning rate wins over the one stored with Adam's state.
  m.SetLearningRates();
  if (!overrides.empty()) sim::WriteFileAtomic(dir + "/config.txt", m.cfg.ToText());
  // Drop metric lines of steps after the checkpoint (an interrupted run may have written them).
  std::ifstream in(dir + "/metrics.jsonl");
  std::string kept, line;
  while (std::getline(in, line)) {
    const size_t at = line.find("\"step\":");
    if (at != std::string::npos && std::strtoll(line.c_str() + at + 7, nullptr, 10) > m.step) continue;
    kept += line + "\n";
  }
  sim::WriteFileAtomic(dir + "/metrics.jsonl", kept);
  return t;
}

Trainer::~Trainer() = default;

void Trainer::Run(const std::atomic<bool>* stop, const std::function<void(const Metric&)>& onMetric) {
  Impl& m = *m_impl;
  std::ofstream metrics(m.dir + "/metrics.jsonl", std::ios::app);
  const int batches = m.cfg.instancesPerEpoch / m.cfg.batch;
  while (m.epoch < m.cfg.epochs) {
    while (m.batchInEpoch < batches) {
      if (stop && stop->load() && m.batchInEpoch % m.cfg.accumulate == 0) {  // between optimiser steps
        m.Save();
        return;
      }
      m.Step(metrics, onMetric);
    }
    m.EndEpoch(metrics, onMetric);
    m.Save();
  }
}

int Trainer::Epoch() const { return m_impl->epoch; }
infer::WeightFile Trainer::CurrentWeights() const { return m_impl->net->ToWeights(); }

// ---------------------------------------------------------------------------------------
// TrainerThread

struct TrainerThread::Shared {
  std::unique_ptr<Trainer> trainer;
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

TrainerThread::TrainerThread(std::unique_ptr<Trainer> trainer) : m_shared(std::make_unique<Shared>()) {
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
  Trainer& trainer = *s.trainer;
  try {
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
      if (!s.interrupt) {
        s.state = State::kDone;
        return;
      }
      if (s.stopRequested) {
        s.state = State::kStopped;
        return;
      }
      s.state = State::kPaused;
      s.wake.wait(lock, [&] { return !s.pauseRequested || s.stopRequested; });
      if (s.stopRequested) {
        s.state = State::kStopped;
        return;
      }
      s.interrupt = false;
      s.state = State::kRunning;
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.error = e.what();
    s.state = State::kFailed;
  }
}
const TrainConfig& Trainer::config() const { return m_impl->cfg; }

std::string BenchEpoch(const TrainConfig& config) {
  const std::string dir = (fs::temp_directory_path() / ("mrta-bench-train-" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  TrainConfig c = config;
  c.epochs = 1;
  const auto t0 = Clock::now();
  std::string report;
  {
    Trainer trainer(c, dir);
    EpochMetrics last;
    trainer.Run(nullptr, [&](const Metric& m) {
      if (m.IsEpoch()) last = m.epoch;
    });
    const double total = std::chrono::duration<double>(Clock::now() - t0).count();
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "one epoch: %d instances, batch %d, %d-%d tasks, %d-%d UAVs, %s/%s, %d threads\n"
                  "| part | seconds |\n|---|---:|\n| sampling rollouts | %.1f |\n| baseline rollouts | %.1f |\n"
                  "| forward/backward | %.1f |\n| optimiser | %.1f |\n| baseline test (%d greedy) | %.1f |\n"
                  "| epoch total (incl. validation of %d) | %.1f |\n| peak memory | %.2f GiB |\n",
                  c.instancesPerEpoch, c.batch, c.tasksMin, c.tasksMax, c.robotsMin, c.robotsMax,
                  infer::ModelKindName(c.model.kind), infer::ContextKindName(c.model.context),
                  ThreadsOf(c),
                  last.timeSamplingS, last.timeBaselineS, last.timeForwardBackwardS,
                  last.timeOptimizerS, c.baselineInstances, last.timeBaselineTestS,
                  c.validationInstances, total, usage.ru_maxrss / (1024.0 * 1024.0));
    report = buf;
  }
  fs::remove_all(dir);
  return report;
}

std::string BenchPass(const TrainConfig& config, int decisions, int repeats) {
  if (config.model.context != infer::ContextKind::kPaper || config.model.dynamic != infer::DynamicKind::kNone) {
    throw std::invalid_argument("bench pass: the paper context without dynamic features only");
  }
  if (decisions < 1 || repeats < 1) throw std::invalid_argument("bench pass: decisions and repeats must be >= 1");
  const std::string problem = config.Check();
  if (!problem.empty()) throw std::invalid_argument("bench pass: " + problem);
  torch::set_num_threads(ThreadsOf(config));
  infer::SingleThreadedBlas();
  torch::manual_seed(config.seed);
  PolicyNet net(config.model);
  KoolInit(*net);
  net->train();
  const int64_t b = config.batch, n = config.tasksMax + 1, t = decisions, robots = config.robotsMax;
  const int64_t k = infer::EffectiveNeighbours(config.model.neighbours, static_cast<int>(n - 1));
  const torch::Tensor nodes = torch::rand({b, n, 3});
  const torch::Tensor neighbours = k > 0 ? torch::randint(0, n, {b, n - 1, k}, torch::kLong) : torch::Tensor();
  DecisionBatch d;
  d.current = torch::randint(0, n, {b, t}, torch::kLong);
  d.own = torch::rand({b, t, infer::kOwnFeatures});
  d.robots = torch::rand({b, t, 4 * robots});
  d.feasible = torch::rand({b, t, n}) < 0.5;
  d.feasible.index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 0}, true);  // the depot
  const torch::Tensor actions = torch::zeros({b, t, 1}, torch::kLong);
  std::vector<double> encode, decode, backward, total;
  for (int r = 0; r < repeats + 2; ++r) {
    net->zero_grad();
    const auto t0 = Clock::now();
    const torch::Tensor h = net->Encode(nodes, neighbours);
    const auto t1 = Clock::now();
    const torch::Tensor loss = net->LogProbs(net->Precompute(h, nodes), d).gather(2, actions).sum();
    const auto t2 = Clock::now();
    loss.backward();
    const auto t3 = Clock::now();
    if (r < 2) continue;  // warm-up
    encode.push_back(Seconds(t0, t1));
    decode.push_back(Seconds(t1, t2));
    backward.push_back(Seconds(t2, t3));
    total.push_back(Seconds(t0, t3));
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s/paper, %lld missions of %d tasks, %d UAVs, %d decisions each, %d threads, median of %d\n"
                "| part | seconds |\n|---|---:|\n| encoder forward | %.3f |\n| decoder forward | %.3f |\n"
                "| backward | %.3f |\n| pass | %.3f |\n",
                infer::ModelKindName(config.model.kind), static_cast<long long>(b), config.tasksMax, config.robotsMax,
                decisions, torch::get_num_threads(), repeats, sim::Median(encode), sim::Median(decode),
                sim::Median(backward), sim::Median(total));
  return buf;
}

}  // namespace mrta::train
