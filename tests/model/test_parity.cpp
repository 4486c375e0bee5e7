// Eigen inference against LibTorch: for randomly initialised CAM and AM with both
// context variants, at every decision of whole greedy missions on the authors'
// scenarios, the log-probabilities agree within 1e-4 and both halves choose the same node,
// on decisions with many feasible nodes and with few (the Eigen half's compact path).
// The Eigen half runs as in the trainer, its larger products by OpenBLAS (infer/blas.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>

#include "mrta/infer/blas.h"
#include "mrta/infer/features.h"
#include "mrta/infer/network.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/policy.h"
#include "mrta/sim/rng.h"
#include "mrta/train/init.h"
#include "nets.h"
#include "rollout.h"

namespace mrta {
namespace {

using infer::ContextKind;
using infer::ModelKind;
using Record = train::RolloutOptions::Record;

/// A sampled rollout's options: stream `seed`, `threads`, what it records, a teacher.
train::RolloutOptions Sampled(uint64_t seed, int threads, Record record = Record::kDecisions,
                              const train::Teacher* teacher = nullptr) {
  train::RolloutOptions o;
  o.decode = train::RolloutOptions::Decode::kSample;
  o.seed = seed;
  o.threads = threads;
  o.record = record;
  o.teacher = teacher;
  return o;
}

/// A greedy rollout on `threads`, recording nothing.
train::RolloutOptions Greedy(int threads) {
  train::RolloutOptions o;
  o.threads = threads;
  return o;
}

/// The width of a decoder's dynamic maps.
int DynamicColumns(infer::DynamicKind kind) { return infer::FeaturesOf(kind).Columns(); }

constexpr double kTolerance = 1e-4;

/// As in the trainer and every mrta command: OpenBLAS on one thread, which then computes
/// the Eigen half's larger products too (infer/blas.h).
class SingleThreadedBlasEnvironment : public ::testing::Environment {
  void SetUp() override { infer::SingleThreadedBlas(); }
};
const ::testing::Environment* const kBlasEnvironment = ::testing::AddGlobalTestEnvironment(new SingleThreadedBlasEnvironment);

/// Random batch-norm statistics and gains, so that AM's normalisation is not the identity, and
/// decoder weights scaled up, so that the distributions are far from uniform (as a
/// trained policy's) and a mismatch cannot hide in near-equal probabilities.
void Sharpen(infer::WeightFile* w, uint64_t seed) {
  sim::Rng rng(seed);
  for (auto& [name, t] : w->tensors) {
    const bool mean = name.find("running_mean") != std::string::npos;
    const bool var = name.find("running_var") != std::string::npos;
    // Kool's uniform +-1/sqrt(D) makes the batch-norm gains tiny and every AM embedding
    // nearly the same; gains of order one keep the nodes apart.
    const bool gain = name.find(".bn") != std::string::npos && name.find(".weight") != std::string::npos;
    const float scale = name.rfind("dec.", 0) == 0 ? 2.0f : 1.0f;
    for (float& v : t.data) {
      if (mean) v = static_cast<float>(rng.Uniform(-0.5, 0.5));
      if (var) v = static_cast<float>(rng.Uniform(0.5, 2.0));
      if (gain) v = static_cast<float>(rng.Uniform(0.5, 1.5));
      if (!mean && !var && !gain) v *= scale;
    }
  }
}

torch::Tensor NodesTensor(const sim::Problem& p) {
  std::vector<float> f = infer::NodeFeatures(p);
  return torch::from_blob(f.data(), {1, p.NumNodes(), 3}, torch::kFloat32).clone();
}

torch::Tensor NeighboursTensor(const sim::Problem& p, int k) {
  const int ke = infer::EffectiveNeighbours(k, p.NumTasks());
  std::vector<int> nb = infer::Neighbours(p, k);
  std::vector<int64_t> wide(nb.begin(), nb.end());
  return torch::from_blob(wide.data(), {1, p.NumTasks(), ke}, torch::kInt64).clone();
}

train::DecisionBatch Decision(const sim::Mission& m, const infer::ModelConfig& c) {
  infer::DecisionFeatures f;
  infer::ComputeDecisionFeatures(m, c, &f);
  train::DecisionBatch d;
  d.current = torch::full({1, 1}, f.current, torch::kInt64);
  d.own = torch::from_blob(f.own, {1, 1, infer::kOwnFeatures}, torch::kFloat32).clone();
  d.robots = torch::from_blob(f.robots.data(), {1, 1, static_cast<int64_t>(f.robots.size())}, torch::kFloat32).clone();
  if (c.context == ContextKind::kPooled) {
    const int64_t others = static_cast<int64_t>(f.others.size() / infer::kOtherFeatures);
    d.others = torch::from_blob(f.others.data(), {1, 1, others, infer::kOtherFeatures}, torch::kFloat32).clone();
    d.othersMask = torch::ones({1, 1, others}, torch::kBool);
  }
  if (c.fleet == infer::FleetCode::kHat) d.fleet = train::FleetTensor(m.NumRobots(), 1, 1);
  std::vector<uint8_t> mask(m.Mask(), m.Mask() + m.problem().NumNodes());
  d.feasible = torch::from_blob(mask.data(), {1, 1, m.problem().NumNodes()}, torch::kUInt8).clone().to(torch::kBool);
  return d;
}

struct Variant {
  ModelKind kind;
  ContextKind context;
  int robots;         // fleet flown
  int embed = 128;    // 48 x 4 heads exercises the generic (not 8 x 16) decision kernels
  int heads = 8;
  infer::DynamicKind dynamic = infer::DynamicKind::kNone;
  infer::ActionKind actions = infer::ActionKind::kRules;
  infer::FleetCode fleet = infer::FleetCode::kNone;
};

/// Flies whole greedy missions of `v` with both halves and compares every decision.
void CheckParity(const Variant& v) {
  torch::NoGradGuard noGrad;
  torch::set_num_threads(1);
  infer::ModelConfig config;
  config.kind = v.kind;
  config.context = v.context;
  config.robots = v.context == ContextKind::kPaper ? v.robots : 0;
  config.embed = v.embed;
  config.heads = v.heads;
  config.dynamic = v.dynamic;
  config.actions = v.actions;
  config.fleet = v.fleet;
  infer::WeightFile weights = train::InitialWeights(config, 7);
  Sharpen(&weights, 3);
  const infer::Network eigen(weights);
  train::PolicyNet torchNet(config);
  torchNet->LoadWeights(weights);
  torchNet->eval();

  sim::GeneratorSpec spec;
  spec.generator = "authors";
  spec.tasks = 200;
  spec.count = 3;
  spec.fleet.robots = v.robots;
  double worst = 0.0, peak = 0.0;
  int decisions = 0, nearTies = 0, flags = 0, lastFlags = 0, graded = 0, few = 0, many = 0;
  for (const sim::Scenario& s : sim::Generate(spec)) {
    auto problem = std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper);
    sim::Mission m(problem);
    infer::Encoding enc;
    eigen.Encode(*problem, &enc);
    const torch::Tensor h = torchNet->Encode(NodesTensor(*problem), NeighboursTensor(*problem, config.neighbours));
    // The encoders agree.
    const std::vector<float> he = enc.NodeEmbeddings();
    const torch::Tensor ht = torch::from_blob(const_cast<float*>(he.data()), h.sizes(), torch::kFloat32);
    ASSERT_LT((ht - h).abs().max().item<double>(), kTolerance) << s.name;
    const train::Precomputed pre = torchNet->Precompute(h, NodesTensor(*problem));
    std::vector<float> logp;
    while (!m.Done()) {
      eigen.LogProbs(m, &enc, &logp);
      train::DecisionBatch db = Decision(m, config);
      const uint8_t* allowed = enc.Actions().Mask();
      // Both decision paths: the kernels over all nodes, and over a compact copy of a few
      // feasible ones (at most 64, network.cpp).
      const int feasibleNodes = static_cast<int>(enc.Actions().Nodes().size());
      const int blocks = (problem->NumNodes() + 31) / 32, compactBlocks = (feasibleNodes + 31) / 32;
      (feasibleNodes <= 64 && compactBlocks < blocks ? few : many) += 1;
      db.feasible = torch::from_blob(const_cast<uint8_t*>(allowed), {1, 1, problem->NumNodes()}, torch::kUInt8)
                        .clone()
                        .to(torch::kBool);
      const int features = DynamicColumns(config.dynamic);
      const bool last = features >= 4, cover = features >= 5;
      if (features >= 3) {
        // Recomputed here from the mission (the rollout records the Eigen encoding's).
        std::vector<float> rivals(problem->NumNodes());
        infer::RivalFeatures(m, allowed, rivals.data());
        db.rivals = torch::from_blob(rivals.data(), {1, 1, problem->NumNodes()}, torch::kFloat32).clone();
        for (float x : rivals) flags += x != 0.0f;
      }
      if (last) {
        std::vector<float> lastChance(problem->NumNodes());
        infer::LastChanceFeatures(m, allowed, lastChance.data());
        db.last = torch::from_blob(lastChance.data(), {1, 1, problem->NumNodes()}, torch::kFloat32).clone();
        for (float x : lastChance) lastFlags += x != 0.0f;
      }
      if (cover) {
        std::vector<float> fractions(problem->NumNodes());
        infer::CoverFeatures(m, allowed, fractions.data());
        db.cover = torch::from_blob(fractions.data(), {1, 1, problem->NumNodes()}, torch::kFloat32).clone();
        for (float x : fractions) graded += x != 0.0f && x != 1.0f;
      }
      const torch::Tensor lt = torchNet->LogProbs(pre, db).view({-1});
      const float* tp = lt.data_ptr<float>();
      int bestE = -1, bestT = -1;
      for (int k = 0; k < problem->NumNodes(); ++k) {
        if (!allowed[k]) {
          ASSERT_TRUE(std::isinf(logp[k]) && logp[k] < 0) << "node " << k;
          ASSERT_TRUE(std::isinf(tp[k]) && tp[k] < 0) << "node " << k;
          continue;
        }
        worst = std::max(worst, std::fabs(static_cast<double>(logp[k]) - tp[k]));
        if (bestE < 0 || logp[k] > logp[bestE]) bestE = k;
        if (bestT < 0 || tp[k] > tp[bestT]) bestT = k;
      }
      peak += std::exp(logp[bestE]);
      ASSERT_LE(worst, kTolerance) << s.name << " decision " << decisions;
      // The same choice wherever it is determined beyond the tolerance; a near-tie (the
      // top two within 2 x tolerance, e.g. both saturated at the tanh clip) may go either way.
      double second = -std::numeric_limits<double>::infinity();
      for (int k = 0; k < problem->NumNodes(); ++k) {
        if (k != bestE && m.IsFeasible(k)) second = std::max(second, static_cast<double>(logp[k]));
      }
      if (logp[bestE] - second > 2 * kTolerance) {
        ASSERT_EQ(bestE, bestT) << s.name << " decision " << decisions;
      } else {
        ++nearTies;
        ASSERT_LE(logp[bestE] - logp[bestT], 2 * kTolerance);
      }
      m.Step(bestE);
      ++decisions;
    }
  }
  EXPECT_GT(decisions, 50);  // whole missions were flown (a lone UAV serves few tasks)
  ::testing::Test::RecordProperty("max_abs_logp_difference", std::to_string(worst));
  ::testing::Test::RecordProperty("mean_top_probability", std::to_string(peak / decisions));
  std::printf("max |logp difference| %.3g, mean probability of the chosen node %.3f, %d decisions, %d near-ties\n",
              worst, peak / decisions, decisions, nearTies);
  EXPECT_LT(nearTies, decisions / 20);
  EXPECT_GT(few, 0) << "decisions over a compact copy of the feasible nodes";
  EXPECT_GT(many, 0) << "decisions over all nodes";
  const int features = DynamicColumns(v.dynamic);
  if (features >= 3) {
    EXPECT_GT(flags, decisions);  // the rival flags were in play
  }
  if (features >= 4) {
    EXPECT_GT(lastFlags, decisions / 10);  // and the last-chance flags
  }
  if (features >= 5) {
    EXPECT_GT(graded, decisions);  // and cover fractions other than the last chance's
  }
}

class Parity : public ::testing::TestWithParam<Variant> {};

TEST_P(Parity, EigenMatchesLibTorchAtEveryDecision) {
  ASSERT_TRUE(infer::BlasActive()) << "the Eigen half's products by OpenBLAS, as in the trainer";
  CheckParity(GetParam());
}

TEST(ParityWithoutBlas, EigenAloneMatchesLibTorchAtEveryDecision) {
  // The Eigen half's own products (em++ builds, binaries without OpenBLAS, OpenBLAS on
  // more than one thread): a paper CAM and a dynamic pooled AM of the generic head shape.
  infer::AllowBlas(false);
  ASSERT_FALSE(infer::BlasActive());
  CheckParity(Variant{ModelKind::kCam, ContextKind::kPaper, 20});
  CheckParity(Variant{ModelKind::kAm, ContextKind::kPooled, 6, 48, 4, infer::DynamicKind::kCover});
  infer::AllowBlas(true);
}

INSTANTIATE_TEST_SUITE_P(Model, Parity,
                         ::testing::Values(Variant{ModelKind::kCam, ContextKind::kPaper, 20},
                                           Variant{ModelKind::kAm, ContextKind::kPaper, 20},
                                           Variant{ModelKind::kCam, ContextKind::kPooled, 20},
                                           Variant{ModelKind::kAm, ContextKind::kPooled, 7},
                                           Variant{ModelKind::kCam, ContextKind::kPooled, 1},
                                           Variant{ModelKind::kAm, ContextKind::kPooled, 5, 48, 4},
                                           Variant{ModelKind::kCam, ContextKind::kPooled, 6, 128, 8,
                                                   infer::DynamicKind::kSlack, infer::ActionKind::kTimely},
                                           Variant{ModelKind::kCam, ContextKind::kPaper, 20, 48, 4,
                                                   infer::DynamicKind::kSlack},
                                           Variant{ModelKind::kCam, ContextKind::kPooled, 5, 128, 8,
                                                   infer::DynamicKind::kRivals, infer::ActionKind::kTimely},
                                           Variant{ModelKind::kAm, ContextKind::kPooled, 8, 48, 4,
                                                   infer::DynamicKind::kRivals},
                                           Variant{ModelKind::kCam, ContextKind::kPooled, 10, 128, 8,
                                                   infer::DynamicKind::kLast, infer::ActionKind::kTimely},
                                           Variant{ModelKind::kAm, ContextKind::kPooled, 6, 48, 4,
                                                   infer::DynamicKind::kLast},
                                           Variant{ModelKind::kCam, ContextKind::kPooled, 10, 128, 8,
                                                   infer::DynamicKind::kCover, infer::ActionKind::kTimely},
                                           Variant{ModelKind::kAm, ContextKind::kPooled, 6, 48, 4,
                                                   infer::DynamicKind::kCover},
                                           Variant{ModelKind::kCam, ContextKind::kPooled, 12, 128, 8,
                                                   infer::DynamicKind::kCover, infer::ActionKind::kTimely,
                                                   infer::FleetCode::kHat}),
                         [](const auto& info) {
                           return std::string(infer::ModelKindName(info.param.kind)) + "_" +
                                  infer::ContextKindName(info.param.context) + "_" + std::to_string(info.param.robots) +
                                  "_d" + std::to_string(info.param.embed) +
                                  (info.param.dynamic != infer::DynamicKind::kNone
                                       ? std::string("_") + infer::DynamicKindName(info.param.dynamic)
                                       : std::string()) +
                                  (info.param.actions == infer::ActionKind::kTimely ? "_timely" : "") +
                                  (info.param.fleet == infer::FleetCode::kHat ? "_hat" : "");
                         });

TEST(CamEncoder, FactoredFormEqualsThePapersSum) {
  torch::NoGradGuard noGrad;
  infer::ModelConfig config;
  train::PolicyNet net(config);
  net->LoadWeights(train::InitialWeights(config, 11));
  sim::GeneratorSpec spec;
  spec.tasks = 60;
  spec.count = 1;
  const auto problem = std::make_shared<const sim::Problem>(sim::Generate(spec)[0], sim::RuleSet::kPaper);
  const torch::Tensor nodes = NodesTensor(*problem), nb = NeighboursTensor(*problem, 5);
  const torch::Tensor fast = net->Encode(nodes, nb);
  const torch::Tensor literal = train::CamEncodeLiteral(*net, nodes, nb);
  EXPECT_LT((fast - literal).abs().max().item<double>(), 1e-5);
}

TEST(EigenDecisions, BitIdenticalWhereverTheHeapPutsTheirBuffers) {
  // A dynamic pooled decoder (every reduction of the decision path), flown greedily again
  // and again with allocations of odd sizes in between: the log-probabilities must not
  // depend on where the buffers land (sampling, best-of-K and resumed runs rely on it).
  infer::ModelConfig config;
  config.context = ContextKind::kPooled;
  config.robots = 0;
  config.dynamic = infer::DynamicKind::kCover;
  config.actions = infer::ActionKind::kTimely;
  config.fleet = infer::FleetCode::kHat;
  infer::WeightFile weights = train::InitialWeights(config, 5);
  Sharpen(&weights, 4);
  const infer::Network net(weights);
  sim::GeneratorSpec spec;
  spec.generator = "authors";
  spec.tasks = 200;
  spec.count = 2;
  spec.fleet.robots = 5;
  for (const sim::Scenario& s : sim::Generate(spec)) {
    auto problem = std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper);
    auto fly = [&] {
      std::vector<float> all, logp;
      infer::Encoding enc;
      net.Encode(*problem, &enc);
      sim::Mission m(problem);
      while (!m.Done()) {
        net.LogProbs(m, &enc, &logp);
        all.insert(all.end(), logp.begin(), logp.end());
        m.Step(static_cast<int>(std::max_element(logp.begin(), logp.end()) - logp.begin()));
      }
      return all;
    };
    const std::vector<float> first = fly();
    std::vector<std::unique_ptr<char[]>> shifts;
    for (int run = 0; run < 6; ++run) {
      shifts.emplace_back(new char[16 * run + 24]);  // glibc chunks of 32, 48, 64, ... bytes: 16-byte shifts
      const std::vector<float> again = fly();
      ASSERT_EQ(again.size(), first.size()) << s.name;
      EXPECT_EQ(std::memcmp(again.data(), first.data(), first.size() * sizeof(float)), 0) << s.name << " run " << run;
    }
  }
}

TEST(CamEncoder, NeighboursArePerInstance) {
  // The authors' code took neighbours from batch item 0 for every instance; ours does not.
  sim::GeneratorSpec spec;
  spec.tasks = 30;
  spec.count = 2;
  const auto scenarios = sim::Generate(spec);
  const sim::Problem a(scenarios[0], sim::RuleSet::kPaper), b(scenarios[1], sim::RuleSet::kPaper);
  EXPECT_NE(infer::Neighbours(a, 5), infer::Neighbours(b, 5));
  // Each row: the 5 nearest other tasks, nearest first.
  const std::vector<int> nb = infer::Neighbours(a, 5);
  for (int i = 1; i <= a.NumTasks(); ++i) {
    double previous = 0.0;
    for (int m = 0; m < 5; ++m) {
      const int j = nb[(i - 1) * 5 + m];
      EXPECT_NE(j, i);
      EXPECT_GE(a.Dist(i, j), previous);
      previous = a.Dist(i, j);
      for (int other = 1; other <= a.NumTasks(); ++other) {
        bool listed = other == i;
        for (int q = 0; q < 5; ++q) listed |= nb[(i - 1) * 5 + q] == other;
        if (!listed) {
          EXPECT_GE(a.Dist(i, other), a.Dist(i, nb[(i - 1) * 5 + 4]));
        }
      }
    }
  }
}

}  // namespace
}  // namespace mrta

namespace mrta {
namespace {

/// The trainer's batched path: B missions x T decisions in one LibTorch pass (as in the
/// teacher-forced step) against Eigen at every decision, for both encoders and contexts.

/// Eigen and LibTorch networks with the same sharpened random weights (paper context for
/// 6 robots, or pooled), the LibTorch one in evaluation mode.
struct Twin {
  infer::ModelConfig config;
  std::unique_ptr<infer::Network> eigen;
  train::PolicyNet net{nullptr};
};
Twin MakeTwin(ModelKind kind, ContextKind context, uint64_t seed, int sharpen,
              infer::ActionKind actions = infer::ActionKind::kRules,
              infer::DynamicKind dynamic = infer::DynamicKind::kNone) {
  Twin t;
  t.config.kind = kind;
  t.config.context = context;
  t.config.actions = actions;
  t.config.dynamic = dynamic;
  t.config.robots = context == ContextKind::kPaper ? 6 : 0;
  infer::WeightFile weights = train::InitialWeights(t.config, seed);
  Sharpen(&weights, sharpen);
  t.eigen = std::make_unique<infer::Network>(weights);
  t.net = train::PolicyNet(t.config);
  t.net->LoadWeights(weights);
  t.net->eval();
  return t;
}

/// `count` paper scenarios of 40 tasks and 6 UAVs carrying `capacity` kits.
std::vector<std::shared_ptr<const sim::Problem>> Problems(int count, int capacity) {
  sim::GeneratorSpec spec;
  spec.tasks = 40;
  spec.count = count;
  spec.fleet.robots = 6;
  spec.fleet.capacity = capacity;
  std::vector<std::shared_ptr<const sim::Problem>> problems;
  for (const sim::Scenario& s : sim::Generate(spec)) problems.push_back(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  return problems;
}

/// The teacher-forced log-probabilities [B, T, N+1] of a recorded rollout.
torch::Tensor TeacherForced(train::PolicyNet& net, const infer::ModelConfig& config,
                            const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                            const train::RolloutBatch& r) {
  const int b = r.missions, t = r.steps, n = r.nodes;
  train::DecisionBatch d;
  d.current = torch::from_blob(const_cast<int64_t*>(r.current.data()), {b, t}, torch::kInt64);
  d.own = torch::from_blob(const_cast<float*>(r.own.data()), {b, t, infer::kOwnFeatures}, torch::kFloat32);
  d.robots = torch::from_blob(const_cast<float*>(r.robots.data()), {b, t, r.robotsWidth}, torch::kFloat32);
  if (config.context == ContextKind::kPooled) {
    d.others = torch::from_blob(const_cast<float*>(r.otherFeatures.data()), {b, t, r.others, infer::kOtherFeatures},
                                torch::kFloat32);
  }
  d.feasible = torch::from_blob(const_cast<uint8_t*>(r.feasible.data()), {b, t, n}, torch::kUInt8).to(torch::kBool);
  auto flags = [&](const std::vector<uint8_t>& v) {
    return torch::from_blob(const_cast<uint8_t*>(v.data()), {b, t, n}, torch::kUInt8).to(torch::kFloat32);
  };
  const int features = DynamicColumns(config.dynamic);
  if (features >= 3) d.rivals = flags(r.rivals);
  if (features >= 4) d.last = flags(r.last);
  if (features >= 5) d.cover = train::CoverTensor(r.cover, {b, t, n});
  if (config.fleet == infer::FleetCode::kHat) d.fleet = train::FleetTensor(problems[0]->NumRobots(), b, t);
  const train::EncoderInputs in = train::MakeEncoderInputs(config, problems);
  const torch::Tensor nodes = torch::from_blob(const_cast<float*>(in.nodeFeatures.data()), {b, n, 3}, torch::kFloat32);
  const torch::Tensor nb = in.neighbours > 0 ? torch::from_blob(const_cast<int64_t*>(in.neighbourIds.data()),
                                                                 {b, n - 1, in.neighbours}, torch::kInt64)
                                             : torch::Tensor();
  return net->LogProbs(net->Precompute(net->Encode(nodes, nb), nodes), d).contiguous();
}

TEST(BatchedParity, TeacherForcedPassMatchesEigenAtEveryDecision) {
  torch::NoGradGuard noGrad;
  for (ModelKind kind : {ModelKind::kCam, ModelKind::kAm}) {
    for (ContextKind context : {ContextKind::kPaper, ContextKind::kPooled}) {
      Twin twin = MakeTwin(kind, context, 9, 4);
      const infer::ModelConfig& config = twin.config;
      const infer::Network& eigen = *twin.eigen;
      train::PolicyNet& net = twin.net;
      const auto problems = Problems(3, 10);
      const train::RolloutBatch r = train::Rollout(eigen, problems, Sampled(5, 2));
      const int b = r.missions, t = r.steps, n = r.nodes;
      const torch::Tensor logp = TeacherForced(net, config, problems, r);
      double worst = 0;
      for (int i = 0; i < b; ++i) {
        // Replay mission i with Eigen and compare every decision's distribution.
        sim::Mission m(problems[i]);
        infer::Encoding enc;
        eigen.Encode(*problems[i], &enc);
        std::vector<float> lp;
        for (int s = 0; s < t && r.valid[static_cast<size_t>(i) * t + s]; ++s) {
          eigen.LogProbs(m, &enc, &lp);
          const float* tp = logp.data_ptr<float>() + (static_cast<size_t>(i) * t + s) * n;
          for (int k = 0; k < n; ++k) {
            if (m.IsFeasible(k)) worst = std::max(worst, std::fabs(static_cast<double>(lp[k]) - tp[k]));
          }
          m.Step(static_cast<int>(r.actions[static_cast<size_t>(i) * t + s]));
        }
        EXPECT_TRUE(m.Done());
      }
      EXPECT_LT(worst, kTolerance) << infer::ModelKindName(kind) << "/" << infer::ContextKindName(context);
    }
  }
}

// With `timely` actions the recorded masks are the policy's action sets (not the rules'),
// and the teacher-forced pass reproduces Eigen's distribution over them.
// Also with rival and last-chance flags and cover fractions: the recorded features are the
// Eigen decoder's, and they matter.
TEST(BatchedParity, TimelyActionsMatchEigenAtEveryDecision) {
  for (infer::DynamicKind dynamic : {infer::DynamicKind::kNone, infer::DynamicKind::kRivals, infer::DynamicKind::kLast,
                                     infer::DynamicKind::kCover}) {
  SCOPED_TRACE(infer::DynamicKindName(dynamic));
  torch::NoGradGuard noGrad;
  Twin twin = MakeTwin(ModelKind::kCam, ContextKind::kPooled, 11, 4, infer::ActionKind::kTimely, dynamic);
  sim::GeneratorSpec spec;
  spec.tasks = 60;
  spec.count = 3;
  spec.fleet.robots = 2;  // few UAVs: late tasks within reach at many decisions
  std::vector<std::shared_ptr<const sim::Problem>> problems;
  for (const sim::Scenario& s : sim::Generate(spec)) problems.push_back(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  const train::RolloutBatch r = train::Rollout(*twin.eigen, problems, Sampled(3, 2, Record::kChoices));
  const int t = r.steps, n = r.nodes;
  const torch::Tensor logp = TeacherForced(twin.net, twin.config, problems, r);
  double worst = 0;
  int narrowed = 0, flagged = 0, lastFlagged = 0, graded = 0;
  const int features = DynamicColumns(dynamic);
  for (int i = 0; i < r.missions; ++i) {
    sim::Mission m(problems[i]);
    infer::Encoding enc;
    twin.eigen->Encode(*problems[i], &enc);
    std::vector<float> lp;
    int s = 0;
    while (!m.Done()) {
      twin.eigen->LogProbs(m, &enc, &lp);
      const infer::ActionSet& a = enc.Actions();
      narrowed += a.size() < m.FeasibleNodes().size();
      if (a.size() < 2) {  // forced: not recorded
        m.Step(a.Nodes()[0]);
        continue;
      }
      const size_t row = static_cast<size_t>(i) * t + s++;
      const float* tp = logp.data_ptr<float>() + row * n;
      for (int k = 0; k < n; ++k) {
        ASSERT_EQ(r.feasible[row * n + k], a.Mask()[k]) << "mission " << i << " node " << k;
        if (a.Mask()[k]) worst = std::max(worst, std::fabs(static_cast<double>(lp[k]) - tp[k]));
        if (dynamic != infer::DynamicKind::kNone) {
          ASSERT_EQ(r.rivals[row * n + k], enc.Rivals()[k]) << "mission " << i << " node " << k;
          flagged += r.rivals[row * n + k];
        }
        if (features >= 4) {
          ASSERT_EQ(r.last[row * n + k], enc.LastChance()[k]) << "mission " << i << " node " << k;
          lastFlagged += r.last[row * n + k];
        }
        if (features >= 5) {
          // The stored code gives back the Eigen decoder's fraction exactly.
          const float fraction = r.cover[row * n + k] == 0 ? 0.0f : 1.0f / static_cast<float>(r.cover[row * n + k]);
          ASSERT_EQ(fraction, enc.Cover()[k]) << "mission " << i << " node " << k;
          ASSERT_EQ(enc.Cover()[k] == 1.0f, enc.LastChance()[k] == 1.0f) << "mission " << i << " node " << k;
          graded += r.cover[row * n + k] > 1;
        }
      }
      m.Step(static_cast<int>(r.actions[row]));
    }
  }
  EXPECT_GT(narrowed, 10);
  EXPECT_LT(worst, kTolerance);
  if (dynamic != infer::DynamicKind::kNone) {
    EXPECT_GT(flagged, 10);
  }
  if (features >= 4) {
    EXPECT_GT(lastFlagged, 10);
  }
  if (features >= 5) {
    EXPECT_GT(graded, 10);
  }
  }
}

// Imitation: the teacher flies (behaviour cloning) and labels every recorded decision
// with its own choice; or the network flies (DAgger) and the teacher only labels.
TEST(Imitation, TheTeacherFliesAndLabelsOrOnlyLabels) {
  Twin twin = MakeTwin(ModelKind::kCam, ContextKind::kPooled, 12, 2, infer::ActionKind::kTimely,
                       infer::DynamicKind::kRivals);
  const auto problems = Problems(3, 4);
  const std::unique_ptr<sim::Policy> slack = sim::MakeClassicalPolicy("slack");
  // Replays every mission: at each decision with a choice, the recorded label must be
  // slack's choice there, and `next(i, s, choice)` is the node flown at recorded decision
  // s (a forced decision flies its only node). The missions' costs go to `costs`.
  int64_t labelled = 0;
  auto replay = [&](const train::RolloutBatch& labels, const std::function<int(int, int, int)>& next,
                    std::vector<double>* costs) {
    for (int i = 0; i < labels.missions; ++i) {
      sim::Mission m(problems[i]);
      sim::Rng rng(1);
      infer::ActionSet a;
      int s = 0;
      while (!m.Done()) {
        a.Compute(m, infer::ActionKind::kTimely);
        const int choice = slack->Choose(m, rng);
        if (a.size() < 2) {
          m.Step(a.Nodes()[0]);
          continue;
        }
        const size_t row = static_cast<size_t>(i) * labels.steps + s;
        ASSERT_EQ(labels.valid[row], 1) << "mission " << i;
        ASSERT_EQ(labels.actions[row], choice) << "mission " << i;
        m.Step(next(i, s++, choice));
        ++labelled;
      }
      costs->push_back(m.Result().cost);
    }
  };

  // Behaviour cloning: slack's own missions (the same costs), labelled with its choices.
  const train::PolicyTeacher cloning(slack->Clone(), train::Flier::kTeacher);
  const train::RolloutBatch bc = train::Rollout(*twin.eigen, problems, Sampled(5, 2, Record::kChoices, &cloning));
  std::vector<double> slackCosts;
  replay(bc, [](int, int, int choice) { return choice; }, &slackCosts);
  if (HasFatalFailure()) return;
  EXPECT_EQ(bc.cost, slackCosts);
  EXPECT_EQ(bc.taught, labelled);
  EXPECT_GT(bc.taught, 50);
  EXPECT_LT(bc.agreed, bc.taught);  // random weights do not already agree everywhere

  // DAgger: the network's sampled missions, labelled with slack's choices at its states.
  const train::PolicyTeacher labelling(slack->Clone(), train::Flier::kNetwork);
  const train::RolloutBatch dagger = train::Rollout(*twin.eigen, problems, Sampled(5, 2, Record::kChoices, &labelling));
  const train::RolloutBatch own = train::Rollout(*twin.eigen, problems, Sampled(5, 2, Record::kChoices));
  EXPECT_EQ(dagger.cost, own.cost);  // the network flew, sampling as without a teacher
  EXPECT_NE(dagger.cost, bc.cost);
  EXPECT_GT(dagger.taught, 50);
  int differ = 0;
  std::vector<double> ownCosts;
  replay(dagger, [&](int i, int s, int choice) {
    const int flown = static_cast<int>(own.actions[static_cast<size_t>(i) * own.steps + s]);
    differ += flown != choice;
    return flown;
  }, &ownCosts);
  if (HasFatalFailure()) return;
  EXPECT_EQ(ownCosts, own.cost);
  EXPECT_GT(differ, 10);  // the network did not fly slack's choices
}

// Deviations: a greedy mission that misses a task is repaired by one other choice (a
// missed task or the runner-up) at a decision before the missed deadlines, greedy after
// it; exactly that decision is recorded, labelled with a node greedy would not choose,
// and only when the repair completes more tasks.
TEST(Imitation, DeviationsLabelTheOneDecisionThatCompletesMore) {
  Twin twin = MakeTwin(ModelKind::kCam, ContextKind::kPooled, 12, 2, infer::ActionKind::kTimely,
                       infer::DynamicKind::kLast);
  const auto problems = Problems(8, 2);
  const train::RolloutBatch greedy = train::Rollout(*twin.eigen, problems, Greedy(2));
  const train::DeviationTeacher deviate(64);
  const train::RolloutBatch r = train::Rollout(*twin.eigen, problems, Sampled(5, 2, Record::kChoices, &deviate));
  int rescued = 0;
  for (int i = 0; i < r.missions; ++i) {
    int rows = 0;
    for (int s = 0; s < r.steps; ++s) rows += r.valid[static_cast<size_t>(i) * r.steps + s];
    if (rows > 0) {
      ++rescued;
      EXPECT_EQ(rows, 1) << "mission " << i;
      EXPECT_GT(r.completed[i], greedy.completed[i]) << "mission " << i;
    } else {
      EXPECT_EQ(r.cost[i], greedy.cost[i]) << "mission " << i;
      EXPECT_EQ(r.decisions[i], greedy.decisions[i]) << "mission " << i;
    }
  }
  EXPECT_GT(rescued, 0);
  EXPECT_EQ(r.labelledMissions, rescued);
  EXPECT_EQ(r.taught, rescued);
  EXPECT_EQ(r.agreed, 0);  // the label is never greedy's own choice
  // Every decision but the recorded ones is accounted as unlabelled (the entropy's denominator).
  const int64_t all = std::accumulate(r.decisions.begin(), r.decisions.end(), int64_t{0});
  EXPECT_EQ(all - r.unlabelledDecisions, rescued);
  // One deviation tried is a subset of 64: never more rescues.
  const train::DeviationTeacher single(1);
  const train::RolloutBatch one = train::Rollout(*twin.eigen, problems, Sampled(5, 2, Record::kChoices, &single));
  EXPECT_LE(one.labelledMissions, rescued);
}

// The trainer does not record forced decisions (one feasible node): the missions, and
// every mission's log-likelihood, must be what they are with every decision recorded.
TEST(BatchedParity, SkippingForcedDecisionsKeepsTheLikelihood) {
  torch::NoGradGuard noGrad;
  for (ContextKind context : {ContextKind::kPaper, ContextKind::kPooled}) {
    Twin twin = MakeTwin(ModelKind::kCam, context, 4, 2);
    const infer::ModelConfig& config = twin.config;
    const infer::Network& eigen = *twin.eigen;
    train::PolicyNet& net = twin.net;
    const auto problems = Problems(4, 3);  // capacity 3: many forced trips home
    const train::RolloutBatch all = train::Rollout(eigen, problems, Sampled(7, 2));
    const train::RolloutBatch skip = train::Rollout(eigen, problems, Sampled(7, 2, Record::kChoices));
    ASSERT_EQ(all.cost, skip.cost);
    ASSERT_EQ(all.decisions, skip.decisions);
    EXPECT_LT(skip.steps, all.steps);
    auto likelihood = [&](const train::RolloutBatch& r) {
      const torch::Tensor logp = TeacherForced(net, config, problems, r);
      const torch::Tensor actions = torch::from_blob(const_cast<int64_t*>(r.actions.data()), {r.missions, r.steps}, torch::kInt64);
      const torch::Tensor valid =
          torch::from_blob(const_cast<uint8_t*>(r.valid.data()), {r.missions, r.steps}, torch::kUInt8).to(torch::kFloat32);
      return (logp.gather(2, actions.unsqueeze(-1)).squeeze(-1) * valid).sum(1);
    };
    const torch::Tensor a = likelihood(all), b = likelihood(skip);
    for (int i = 0; i < all.missions; ++i) {
      EXPECT_NEAR(a[i].item<double>(), b[i].item<double>(), 1e-3 + 1e-5 * std::fabs(a[i].item<double>()))
          << infer::ContextKindName(context) << " mission " << i;
    }
  }
}

TEST(BatchedParity, BatchEncodingEqualsOneByOne) {
  torch::NoGradGuard noGrad;
  for (ModelKind kind : {ModelKind::kCam, ModelKind::kAm}) {
    infer::ModelConfig config;
    config.kind = kind;
    train::PolicyNet net(config);
    infer::WeightFile w = train::InitialWeights(config, 2);
    Sharpen(&w, 1);
    net->LoadWeights(w);
    net->eval();
    sim::GeneratorSpec spec;
    spec.tasks = 25;
    spec.count = 2;
    const auto scenarios = sim::Generate(spec);
    const sim::Problem a(scenarios[0], sim::RuleSet::kPaper), b(scenarios[1], sim::RuleSet::kPaper);
    const bool cam = kind == ModelKind::kCam;
    const torch::Tensor ha = net->Encode(NodesTensor(a), cam ? NeighboursTensor(a, 5) : torch::Tensor());
    const torch::Tensor hb = net->Encode(NodesTensor(b), cam ? NeighboursTensor(b, 5) : torch::Tensor());
    const torch::Tensor both = net->Encode(torch::cat({NodesTensor(a), NodesTensor(b)}),
                                           cam ? torch::cat({NeighboursTensor(a, 5), NeighboursTensor(b, 5)}) : torch::Tensor());
    EXPECT_LT((both - torch::cat({ha, hb})).abs().max().item<double>(), 1e-5) << infer::ModelKindName(kind);
  }
}

TEST(PooledContext, InvariantToTheOrderOfTheOtherRobots) {
  torch::NoGradGuard noGrad;
  infer::ModelConfig config;
  config.context = ContextKind::kPooled;
  config.robots = 0;
  train::PolicyNet net(config);
  net->LoadWeights(train::InitialWeights(config, 3));
  sim::GeneratorSpec spec;
  spec.tasks = 30;
  spec.count = 1;
  spec.fleet.robots = 5;
  const auto problem = std::make_shared<const sim::Problem>(sim::Generate(spec)[0], sim::RuleSet::kPaper);
  sim::Mission m(problem);
  for (int i = 0; i < 7; ++i) m.Step(m.FeasibleNodes()[m.FeasibleNodes().size() / 2]);
  const torch::Tensor nodes = NodesTensor(*problem);
  const train::Precomputed pre = net->Precompute(net->Encode(nodes, NeighboursTensor(*problem, 5)), nodes);
  train::DecisionBatch d = Decision(m, config);
  const torch::Tensor base = net->LogProbs(pre, d);
  d.others = d.others.flip(2);  // reverse the other robots
  const torch::Tensor flipped = net->LogProbs(pre, d);
  const torch::Tensor feasible = d.feasible;
  EXPECT_LT((base - flipped).masked_fill(feasible.logical_not(), 0).abs().max().item<double>(), 1e-5);
}

}  // namespace
}  // namespace mrta
