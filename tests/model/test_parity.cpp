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
#include "parity_support.h"
#include "rollout.h"

namespace mrta {
namespace {

/// As in the trainer and every mrta command: OpenBLAS on one thread, which then computes
/// the Eigen half's larger products too (infer/blas.h).
class SingleThreadedBlasEnvironment : public ::testing::Environment {
  void SetUp() override { infer::SingleThreadedBlas(); }
};
const ::testing::Environment* const kBlasEnvironment = ::testing::AddGlobalTestEnvironment(new SingleThreadedBlasEnvironment);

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
  const infer::ModelConfig config = ShippedPooledCam();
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
