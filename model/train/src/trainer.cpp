// REINFORCE with a greedy-rollout baseline on CPU (see trainer.h for the loop), and
// imitation of a teacher.
#include "mrta/train/trainer.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

#include "baselines.h"
#include "communicator.h"
#include "trainer_impl.h"
#include "init_from.h"
#include "known_sets.h"
#include "mrta/infer/blas.h"
#include "mrta/infer/features.h"
#include "mrta/infer/policy.h"
#include "mrta/sim/files.h"
#include "mrta/sim/policy.h"
#include "mrta/train/run_lock.h"
#include "nets.h"
#include "problems.h"
#include "rollout.h"
#include "selection.h"

namespace mrta::train {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();  // logged as null

double Seconds(Clock::time_point from, Clock::time_point to) { return std::chrono::duration<double>(to - from).count(); }

/// The teacher an imitate= or imitate_others= spec names: `deviate`, a classical policy
/// or a network policy spec (its file read now). Throws for a bad spec or file.
std::unique_ptr<Teacher> MakeTeacher(const TrainConfig& c, const std::string& spec) {
  if (spec == "deviate") return std::make_unique<DeviationTeacher>(c.imitateSamples);
  const Flier flies = c.imitateFlyTeacher ? Flier::kTeacher : Flier::kNetwork;
  if (std::unique_ptr<sim::Policy> classical = sim::MakeClassicalPolicy(spec)) {
    return std::make_unique<PolicyTeacher>(std::move(classical), flies);
  }
  if (std::unique_ptr<sim::Policy> network = infer::MakeNetworkPolicyFromSpec(spec)) {
    return std::make_unique<PolicyTeacher>(std::move(network), flies);
  }
  throw std::invalid_argument("no teacher");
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

void Trainer::Impl::SetLearningRates() {
  for (torch::optim::OptimizerParamGroup& group : optimizer->param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(LearningRate());
  }
}

void Trainer::Impl::Setup() {
  // Keep freed large blocks instead of returning them to the OS and faulting them in
  // again at every step (spec/toolchain.md: a backward pass 2.7 s -> 0.8 s).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  torch::set_num_threads(Threads());
  infer::SingleThreadedBlas();
  SetBatchNormCommunicator(comm);
  net = PolicyNet(cfg.model);
  optimizer = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(cfg.learningRate));
  SetLearningRates();
  selection = std::make_unique<Selection>(cfg, Threads(), comm);
  // The teachers now, so that a bad file or option stops the run before its first step.
  teacher.reset();
  othersTeacher.reset();
  for (const auto& [key, spec, slot] : {std::tuple{"imitate", &cfg.imitate, &teacher},
                                        std::tuple{"imitate_others", &cfg.imitateOthers, &othersTeacher}}) {
    if (spec->empty()) continue;
    try {
      *slot = MakeTeacher(cfg, *spec);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("train config: ") + key + "=" + *spec + ": " + e.what());
    }
  }
}

// One step, after Kool's train_batch: the batch's instances; one encoder pass with
// autograd; the policy samples a mission on each (or the teacher's missions are flown);
// the baseline; one teacher-forced pass over every recorded decision; the loss and its
// gradient; with the last batch of an accumulation group, clipping and Adam.
void Trainer::Impl::Step(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric) {
  const auto t0 = Clock::now();
  // accumulate > 1: this batch's place in the optimiser step; with a fleet split the
  // places alternate between the split's fleets and the others.
  const int slot = batchInEpoch % cfg.accumulate;
  const bool alternate = cfg.accumulate > 1 && (cfg.imitateRobotsMin > 0 || cfg.imitateRobotsMax > 0);
  if (slot == 0) {
    optimizer->zero_grad();
    stepLearned = false;
  }

  // The instances: batch / samples of them, each flown `samples` times (consecutive).
  const int per = cfg.samples;
  const FleetSide side = !alternate ? FleetSide::kAny : slot % 2 == 0 ? FleetSide::kInside : FleetSide::kOutside;
  const ProblemList batchProblems = MakeProblems(cfg, BatchStream(epoch, batchInEpoch), cfg.batch / per, side);
  // This rank's instances: a contiguous share, so that the ranks' missions in rank order
  // are the one process's (every rank draws the whole batch: the union cannot depend on
  // the world size).
  const int instances = static_cast<int>(batchProblems.size());
  const Shard mine = comm ? ShardOf(instances, World(), Rank()) : Shard{0, instances};
  ProblemList problems(batchProblems.begin() + mine.begin, batchProblems.begin() + mine.end);
  // Imitation (with imitate_robots_min/max, on the fleets in that range only; the others
  // imitate imitate_others when it is set) or REINFORCE.
  const int fleet = problems[0]->NumRobots();
  const bool inRange = InSplit(cfg, fleet);
  const bool others = !inRange && othersTeacher;
  const Teacher* stepTeacher = others ? othersTeacher.get() : inRange ? teacher.get() : nullptr;
  const bool imitating = stepTeacher != nullptr;
  // Copies of an instance fly differently only when the network samples them: not for a
  // scripted lesson (deviations) nor for a teacher that flies its own missions.
  const bool sameCopies = imitating && (stepTeacher->Scripted() || stepTeacher->TeacherFlies());
  const int copiesPer = per > 1 && !sameCopies ? per : 1;
  if (per > 1 && !sameCopies) {
    ProblemList copies;
    for (const auto& p : problems) copies.insert(copies.end(), per, p);
    problems.swap(copies);
  }
  const int b = static_cast<int>(problems.size());  // this rank's missions
  const int bAll = instances * copiesPer;           // the step's
  const int nodes = problems[0]->NumNodes();

  // The current weights' Eigen snapshot, taken before the encoder pass below updates
  // batch normalisation's running statistics.
  net->train();
  const infer::Network current(net->ToWeights());
  // An imitating step may teach nothing (no repair, no label inside the action set); then
  // those statistics (buffers, saved with the weights) are put back as well, so that such
  // a step changes nothing.
  std::vector<torch::Tensor> savedBuffers;
  if (imitating) {
    for (const torch::Tensor& buffer : net->buffers()) savedBuffers.push_back(buffer.detach().clone());
  }
  // One encoder pass per step, with autograd: the rollouts fly on its values and the
  // teacher-forced pass below differentiates through the same graph (batch normalisation
  // sees the batch once, as in the authors' code). A batch with dynamic missions (CAM
  // only, TrainConfig::Check) flies on the snapshot's own encodings of its known sets,
  // and its pass encodes them after the rollouts (known_sets.h).
  const bool dynamicBatch =
      std::any_of(problems.begin(), problems.end(), [](const auto& p) { return p->Dynamic(); });
  const EncoderInputs inputs = MakeEncoderInputs(cfg.model, problems);
  const torch::Tensor nodesT = FloatTensor(inputs.nodeFeatures, {b, nodes, 3});
  torch::Tensor h;
  std::vector<float> embeddings;
  if (!dynamicBatch) {
    const torch::Tensor nbT =
        inputs.neighbours > 0 ? LongTensor(inputs.neighbourIds, {b, nodes - 1, inputs.neighbours}) : torch::Tensor();
    h = net->Encode(nodesT, nbT);
    const torch::Tensor hc = h.detach().contiguous();
    embeddings.assign(hc.data_ptr<float>(), hc.data_ptr<float>() + hc.numel());
  }

  // The missions: sampled by the snapshot on those embeddings, every decision with a
  // choice recorded (and labelled, when imitating).
  RolloutOptions fly;
  fly.decode = RolloutOptions::Decode::kSample;
  fly.seed = sim::Rng::ForStream(cfg.seed, BatchStream(epoch, batchInEpoch)).Bits();
  fly.firstStream = static_cast<uint64_t>(mine.begin) * copiesPer;
  fly.threads = Threads();
  fly.record = RolloutOptions::Record::kChoices;
  fly.embeddings = dynamicBatch ? nullptr : embeddings.data();
  fly.teacher = stepTeacher;
  RolloutBatch r;
  try {
    r = Rollout(current, problems, fly);
  } catch (const std::exception& e) {
    if (!imitating) throw;
    throw std::invalid_argument(std::string("train: teacher ") + (others ? "imitate_others=" + cfg.imitateOthers
                                                                         : "imitate=" + cfg.imitate) +
                                " on " + std::to_string(nodes - 1) + " tasks, " + std::to_string(fleet) +
                                " robots: " + e.what());
  }
  const auto t1 = Clock::now();

  // The baseline of each mission (none when imitating: the loss is the labels' likelihood).
  std::vector<double> base(b, kNaN);
  if (!imitating) base = baseline->Eval(problems, r, epoch);
  const auto t2 = Clock::now();

  // The step's imitation counts, over every rank's shard.
  double counts[4] = {double(r.taught), double(r.agreed), double(r.labelledMissions), double(r.unlabelledDecisions)};
  if (comm && imitating) comm->AllReduceSum(counts, 4);
  const int64_t taught = static_cast<int64_t>(counts[0]);
  // Nothing to learn (imitating with no recorded label): no pass and no step, so that
  // Adam's moments do not carry the weights on with stale gradients.
  const bool learn = !imitating || taught > 0;
  if (!learn && !savedBuffers.empty()) {
    torch::NoGradGuard noGrad;
    const std::vector<torch::Tensor> buffers = net->buffers();
    for (size_t i = 0; i < buffers.size(); ++i) buffers[i].copy_(savedBuffers[i]);
  }
  auto t3 = t2;
  double loss = kNaN, gradNorm = kNaN, entropy = kNaN;
  double entropyParts[3] = {0, 0, 0};  // data-parallel: this shard's loss, entropy sum and decisions
  // The pass's inputs: from_blob views of these arrays, which autograd keeps until backward.
  EncoderInputs setInputs;
  std::vector<RolloutBatch> setDecisions;
  // A shard without a recorded decision has nothing to differentiate (its gradient: 0).
  if (learn && (!comm || r.steps > 0)) {
    // Teacher-forced pass: every recorded decision's log-probability, with autograd; the
    // sum of each mission's (B) and their entropy.
    torch::Tensor chosen = torch::zeros({b});
    double entropySum = 0;
    auto pass = [&](const RolloutBatch& part, const Precomputed& pre) {
      const DecisionBatch d = RecordedDecisions(cfg.model, part, fleet);
      const torch::Tensor actions = LongTensor(part.actions, {b, part.steps});
      const torch::Tensor valid = BoolTensor(part.valid, {b, part.steps}).to(torch::kFloat32);
      const torch::Tensor logp = net->LogProbs(pre, d);  // [B, T, N+1]
      chosen = chosen + (logp.gather(2, actions.unsqueeze(-1)).squeeze(-1) * valid).sum(1);
      torch::NoGradGuard noGrad;
      const torch::Tensor p = logp.exp();
      const torch::Tensor plogp = torch::where(d.feasible, p * logp, torch::zeros_like(p)).sum(-1);  // [B, T]
      entropySum -= (plogp * valid).sum().item<double>();
    };
    if (r.knownSets == 0) {
      pass(r, net->Precompute(h, nodesT));
    } else {
      // Dynamic: each (mission, known set) encoded, each set's decisions on its encoding.
      const int sets = r.knownSets;
      setInputs = KnownSetInputs(cfg.model, problems, r);
      const torch::Tensor nodesAll = FloatTensor(setInputs.nodeFeatures, {b * sets, nodes, 3});
      const torch::Tensor nbAll = setInputs.neighbours > 0
                                      ? LongTensor(setInputs.neighbourIds, {b * sets, nodes - 1, setInputs.neighbours})
                                      : torch::Tensor();
      h = net->Encode(nodesAll, nbAll);
      const torch::Tensor hs = h.view({b, sets, nodes, h.size(2)});
      const torch::Tensor known = BoolTensor(r.known, {b, sets, nodes});
      for (int g = 0; g < sets; ++g) setDecisions.push_back(KnownSetDecisions(r, g));
      for (int g = 0; g < sets; ++g) {
        if (setDecisions[g].steps == 0) continue;
        pass(setDecisions[g], net->Precompute(hs.select(1, g), nodesT, known.select(1, g)));
      }
    }
    torch::Tensor lossT;
    if (imitating) {
      // The mean negative log-likelihood of the teacher's choices over the recorded decisions.
      lossT = -chosen.sum() / std::max<int64_t>(1, taught);
    } else {
      std::vector<double> advantage(b);
      for (int i = 0; i < b; ++i) advantage[i] = r.cost[i] - base[i];
      const torch::Tensor terms = torch::tensor(advantage, torch::kFloat64).to(torch::kFloat32) * chosen;
      // Data-parallel: this shard's sum over the step's missions; the ranks' gradients add
      // up to the one-process mean's.
      lossT = comm ? terms.sum() / bAll : terms.mean();
    }
    (cfg.accumulate > 1 ? lossT / cfg.accumulate : lossT).backward();  // summed over the step's batches
    loss = lossT.item<double>();
    stepLearned = true;
    t3 = Clock::now();
    // Mean over every decision; the forced ones (not recorded) have entropy 0.
    const double all = std::accumulate(r.decisions.begin(), r.decisions.end(), 0.0) - r.unlabelledDecisions;
    entropy = entropySum / std::max(1.0, all);
    entropyParts[0] = loss, entropyParts[1] = entropySum, entropyParts[2] = all;
  } else if (learn) {
    stepLearned = true;  // another shard's decisions teach this step
    // The encoder's collectives (batch normalisation) as the others run them; a dynamic
    // batch is CAM's, whose encoder has none.
    if (h.defined()) (h.sum() * 0).backward();
    entropyParts[2] = std::accumulate(r.decisions.begin(), r.decisions.end(), 0.0) - r.unlabelledDecisions;
  }
  if (comm && learn) {
    comm->AllReduceSum(entropyParts, 3);
    loss = entropyParts[0];
    entropy = entropyParts[1] / std::max(1.0, entropyParts[2]);
  }
  // The optimiser steps after the last batch of its group, if any of them taught something.
  auto t4 = t3;
  if (slot == cfg.accumulate - 1 && stepLearned) {
    const auto tStep = Clock::now();
    if (comm) AllReduceGradients();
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

  // The step's missions, every rank's in order: (cost, baseline) pairs.
  std::vector<double> costs = r.cost;
  if (comm) {
    std::vector<double> pairs;
    for (int i = 0; i < b; ++i) pairs.insert(pairs.end(), {r.cost[i], base[i]});
    std::vector<int> sizes = ShardSizes(instances, World());
    for (int& n : sizes) n *= 2 * copiesPer;
    const std::vector<double> all = comm->AllGather(pairs, sizes);
    costs.clear(), base.clear();
    for (size_t i = 0; i + 1 < all.size(); i += 2) costs.push_back(all[i]), base.push_back(all[i + 1]);
  }

  StepMetrics m;
  m.epoch = epoch;
  m.step = step;
  m.batch = batchInEpoch;
  m.tasks = nodes - 1;
  m.robots = fleet;
  m.cost = Mean(costs);
  m.baselineCost = Mean(base);
  m.loss = loss;
  m.gradNorm = gradNorm;
  m.gradNormClipped = std::min(gradNorm, cfg.gradClip);
  m.learningRate = LearningRate();
  m.entropy = entropy;
  m.instancesPerS = bAll / stepTime;
  if (imitating && taught > 0) m.imitationAccuracy = counts[1] / counts[0];
  if (imitating) m.imitationMissions = counts[2];
  if (comm) {
    m.worldSize = World();
    m.communicationS = comm->TakeSeconds();
    tCommunication += m.communicationS;
  }
  Emit(metrics, onMetric, MakeMetric(m));
}

void Trainer::Impl::EndEpoch(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric) {
  EpochMetrics m;
  m.epoch = epoch;
  m.step = step;
  // The baseline test: candidate against baseline, greedy, on the baseline's instance set.
  const auto t0 = Clock::now();
  const infer::WeightFile weights = Weights();
  if (comm) CheckSameWeights(weights);
  const infer::Network current(weights);
  baseline->EpochCallback(weights, epoch, &m);
  tBaselineTest = Seconds(t0, Clock::now());

  // Validation on a fixed set; with a selection set, that decides the best policy instead.
  const GreedyResult val = FlyGreedy(current, MakeSet(cfg, cfg.validationInstances, ValidationStream), Threads(), comm);
  m.validationCost = Mean(val.costs);
  m.validationCompletion = val.completion;
  const bool improved = m.validationCost < bestValidation;
  if (improved) bestValidation = m.validationCost;
  bool best = improved;
  if (!selection->Empty()) {
    const std::optional<double> key = selection->Evaluate(current, &m);
    best = key && *key < bestSelection;
    if (best) bestSelection = *key;
    m.bestSelection = cfg.selectionWin ? -bestSelection : bestSelection;
  }
  if (best && Writer()) current.weights().Write(dir + "/policy-best.bin");
  if (Writer()) current.weights().Write(dir + "/policy-last.bin");
  m.bestValidationCost = bestValidation;
  m.policyBest = best;
  m.timeSamplingS = tSample;
  m.timeBaselineS = tBaseline;
  m.timeForwardBackwardS = tForwardBackward;
  m.timeOptimizerS = tOptimizer;
  m.timeBaselineTestS = tBaselineTest;
  if (comm) {
    m.worldSize = World();
    m.timeCommunicationS = tCommunication + comm->TakeSeconds();
  }
  Emit(metrics, onMetric, MakeMetric(m));
  ++epoch;
  batchInEpoch = 0;
  tSample = tBaseline = tForwardBackward = tOptimizer = tCommunication = 0;
  if (cfg.lrDecay != 1.0 || !cfg.lrSteps.empty()) SetLearningRates();
}

void Trainer::Impl::Save() const {
  if (Writer()) sim::WriteFileAtomic(dir + "/checkpoint.bin", StateBytes());
}

std::string Trainer::Impl::StateBytes() const {
  // One archive: weights and batch-norm statistics, Adam's state, the baseline policy,
  // the counters. Serialised in memory (then written atomically, or sent to the ranks).
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive model, adam;
  net->save(model);
  optimizer->save(adam);
  archive.write("model", model);
  archive.write("adam", adam);
  const BaselineState b = baseline->State();
  const std::string bl = b.policy.Serialize();
  archive.write("baseline", torch::from_blob(const_cast<char*>(bl.data()), {static_cast<int64_t>(bl.size())}, torch::kUInt8).clone());
  archive.write("counters", torch::tensor({int64_t(epoch), int64_t(batchInEpoch), step, int64_t(b.generation),
                                           int64_t(b.emaReady)}));
  archive.write("reals", torch::tensor({bestValidation, b.ema, bestSelection}, torch::kFloat64));
  std::ostringstream bytes;
  archive.save_to(bytes);
  return bytes.str();
}

void Trainer::Impl::Load(const std::string& state) {
  torch::serialize::InputArchive archive, model, adam;
  std::istringstream bytes(state);
  archive.load_from(bytes);
  archive.read("model", model);
  archive.read("adam", adam);
  net->load(model);
  optimizer->load(adam);
  torch::Tensor bl, counters, reals;
  archive.read("baseline", bl);
  archive.read("counters", counters);
  archive.read("reals", reals);
  BaselineState b;
  b.policy = infer::WeightFile::Parse(std::string(reinterpret_cast<const char*>(bl.data_ptr<uint8_t>()), bl.numel()),
                                      dir + "/checkpoint.bin (baseline)");
  epoch = static_cast<int>(counters[0].item<int64_t>());
  batchInEpoch = static_cast<int>(counters[1].item<int64_t>());
  step = counters[2].item<int64_t>();
  b.generation = static_cast<int>(counters[3].item<int64_t>());
  b.emaReady = counters[4].item<int64_t>() != 0;
  bestValidation = reals[0].item<double>();
  b.ema = reals[1].item<double>();
  // Checkpoints before `selection` existed hold two reals.
  bestSelection = reals.numel() > 2 ? reals[2].item<double>() : std::numeric_limits<double>::infinity();
  baseline = MakeBaseline(cfg, b.policy, Threads(), comm);
  baseline->Restore(b);
}

Trainer::Trainer() : m_impl(std::make_unique<Impl>()) {}

Trainer::Trainer(const TrainConfig& config, const std::string& dir) : Trainer() {
  const std::string problem = config.Check();
  if (!problem.empty()) throw std::invalid_argument("train config: " + problem);
  Impl& m = *m_impl;
  m.Join(config);  // data-parallel: every rank, before anything else
  // A directory this call creates is removed again if the run cannot start (a bad init
  // file, a missing selection file), so that a failed --out leaves nothing behind. Only
  // rank 0 touches the directory.
  bool created = false;
  std::exception_ptr failure;
  try {
    created = m.Writer() && fs::create_directories(dir);
    if (m.Writer()) m.lock = std::make_unique<RunLock>(dir);
    if (m.Writer() && fs::exists(dir + "/checkpoint.bin")) {
      throw std::invalid_argument(dir + " already holds a run (use --resume " + dir + ")");
    }
    for (const char* out : {"/policy-best.bin", "/policy-last.bin", "/checkpoint.bin"}) {
      if (sim::SameFile(config.init, dir + out)) {
        throw std::invalid_argument("train config: init=" + config.init + " is " + dir + out +
                                    ", which the run overwrites; copy it elsewhere first");
      }
    }
    m.cfg = config;
    m.dir = dir;
    m.Setup();
    torch::manual_seed(config.seed);
    KoolInit(*m.net);
    if (!config.init.empty()) m.net->LoadWeights(InitialWeights(config, m.net->ToWeights()));
    m.baseline = MakeBaseline(m.cfg, m.net->ToWeights(), m.Threads(), m.comm);
  } catch (...) {
    std::error_code ec;
    if (created && m.lock) {
      m.lock.reset();
      fs::remove(dir + "/" + RunLock::kFileName, ec);
    }
    if (created && fs::is_empty(dir, ec)) fs::remove(dir, ec);
    failure = std::current_exception();
  }
  m.Agree(failure);
  if (m.comm) m.ShareState();
  if (!m.Writer()) return;
  sim::WriteFileAtomic(dir + "/config.txt", config.ToText());
  sim::WriteFileAtomic(dir + "/metrics.jsonl", "");
  m.Save();
}

namespace {

/// A run directory's metrics.jsonl: "" when it does not exist.
std::string ReadMetricsText(const std::string& path) {
  return fs::exists(path) ? sim::ReadWholeFile(path, {sim::kMaxDataFileBytes, sim::Pipes::kRead, "metrics log"}) : "";
}

}  // namespace

std::unique_ptr<Trainer> Trainer::Resume(const std::string& dir, const std::string& overrides) {
  std::unique_ptr<Trainer> t(new Trainer());
  Impl& m = *t->m_impl;
  m.dir = dir;
  // Data-parallel: rank 0's directory is the run's; another rank may not see it (another
  // machine) and then joins with the timeout of --set dist_timeout or the default.
  std::string configText, state;
  std::exception_ptr failure;
  try {
    if (!fs::exists(dir + "/config.txt")) throw std::invalid_argument(dir + " holds no run (no config.txt)");
    configText = sim::ReadWholeFile(dir + "/config.txt", {sim::kMaxTextFileBytes, sim::Pipes::kRead, "training configuration"});
  } catch (...) {
    failure = std::current_exception();
  }
  {
    TrainConfig probe;
    probe.Apply(configText + "\n" + overrides);
    m.Join(probe);
  }
  if (m.Writer() && !failure) {
    try {
      // Before the checkpoint is read: another trainer may be rewriting these files.
      m.lock = std::make_unique<RunLock>(dir);
      // A writer killed mid-write left its temporary file; its process is gone.
      sim::RemoveStaleTempFiles(dir);
    } catch (...) {
      failure = std::current_exception();
    }
  }
  if (m.comm) {
    if (!m.Writer()) failure = nullptr;
    m.Agree(failure);
    m.comm->Broadcast(&configText, 0);
  } else if (failure) {
    std::rethrow_exception(failure);
  }
  try {
    t->ResumeSetup(configText, overrides);
  } catch (...) {
    failure = std::current_exception();
  }
  m.Agree(failure);
  try {
    if (m.Writer()) {
      state = sim::ReadWholeFile(dir + "/checkpoint.bin", {sim::kMaxCheckpointBytes, sim::Pipes::kRefuse, "checkpoint"});
    }
  } catch (...) {
    failure = std::current_exception();
  }
  m.Agree(failure);
  if (m.comm) m.comm->Broadcast(&state, 0);
  try {
    m.Load(state);
  } catch (...) {
    failure = std::current_exception();
  }
  m.Agree(failure);
  if (m.resumeNewSelection) m.bestSelection = std::numeric_limits<double>::infinity();
  // The configured learning rate wins over the one stored with Adam's state.
  m.SetLearningRates();
  if (!m.Writer()) return t;
  if (!overrides.empty()) sim::WriteFileAtomic(dir + "/config.txt", m.cfg.ToText());
  // Drop metric lines of steps after the checkpoint (an interrupted run may have written
  // them), and a half-written last line.
  std::string kept;
  std::istringstream in(ReadMetricsText(dir + "/metrics.jsonl"));
  for (std::string line; std::getline(in, line);) {
    Metric metric;
    if (!ParseMetric(line, &metric) || (metric.IsStep() ? metric.step.step : metric.epoch.step) > m.step) continue;
    kept += line + "\n";
  }
  sim::WriteFileAtomic(dir + "/metrics.jsonl", kept);
  return t;
}

void Trainer::ResumeSetup(const std::string& configText, const std::string& overrides) {
  Impl& m = *m_impl;
  const std::string& dir = m.dir;
  const std::string problem = m.cfg.Apply(configText);
  if (!problem.empty()) throw std::invalid_argument(dir + "/config.txt: " + problem);
  bool newSelection = false;  // a selection set given now starts its own record
  if (!overrides.empty()) {
    bool newImitate = false, newRobotsMin = false, newRobotsMax = false, newOthers = false;
    // Only what does not change the run's instances or architecture may change.
    std::istringstream in(overrides);
    for (std::string line; std::getline(in, line);) {
      if (line.empty()) continue;
      const std::string key = line.substr(0, line.find('='));
      newSelection = newSelection || key == "selection" || key == "selection_reference" || key == "selection_rule";
      newImitate = newImitate || key == "imitate";
      newRobotsMin = newRobotsMin || key == "imitate_robots_min";
      newOthers = newOthers || key == "imitate_others";
      newRobotsMax = newRobotsMax || key == "imitate_robots_max";
      if (!TrainConfig::ResumableKey(key)) {
        throw std::invalid_argument("--set " + key + ": a resumed run can change only " + TrainConfig::ResumableKeys());
      }
    }
    // A new imitate= ends the fleet split (with its teacher of the other fleets) unless
    // they are given too.
    const std::string reset = std::string(newImitate && !newRobotsMin ? "imitate_robots_min=0\n" : "") +
                              (newImitate && !newRobotsMax ? "imitate_robots_max=0\n" : "") +
                              (newImitate && !newRobotsMin && !newRobotsMax && !newOthers ? "imitate_others=\n" : "");
    const std::string bad = m.cfg.Apply(reset + overrides);
    if (!bad.empty()) throw std::invalid_argument("--set: " + bad);
  }
  m.Setup();
  m.resumeNewSelection = newSelection;
}

Trainer::~Trainer() = default;

void Trainer::Run(const std::atomic<bool>* stop, const std::function<void(const Metric&)>& onMetric) {
  Impl& m = *m_impl;
  std::ofstream metrics;
  if (m.Writer()) metrics.open(m.dir + "/metrics.jsonl", std::ios::app);
  const int batches = m.cfg.instancesPerEpoch / m.cfg.batch;
  while (m.epoch < m.cfg.epochs) {
    while (m.batchInEpoch < batches) {
      // Between optimiser steps; data-parallel: a stop asked of any rank stops them all here.
      if (m.batchInEpoch % m.cfg.accumulate == 0 && m.StopAsked(stop)) {
        m.Save();
        m.StopAsked(nullptr);  // data-parallel: no rank goes on before rank 0 has written
        return;
      }
      m.Step(metrics, onMetric);
    }
    m.EndEpoch(metrics, onMetric);
    m.Save();
  }
  // Finished: what writers killed mid-write (earlier processes) left behind goes.
  if (m.Writer()) sim::RemoveStaleTempFiles(m.dir);
  // A recipe's next stage reads this one's files: every rank waits for rank 0's.
  m.StopAsked(nullptr);
}

int Trainer::Epoch() const { return m_impl->epoch; }
infer::WeightFile Trainer::CurrentWeights() const { return m_impl->Weights(); }
const TrainConfig& Trainer::config() const { return m_impl->cfg; }

}  // namespace mrta::train
