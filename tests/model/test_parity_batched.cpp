// The trainer's batched path against Eigen: B missions x T decisions in one LibTorch pass
// (as in the teacher-forced step) at every decision, rollouts' records, imitation labels.
#include <gtest/gtest.h>

#include "parity_support.h"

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
  const int b = r.missions, n = r.nodes;
  const train::DecisionBatch d = train::RecordedDecisions(config, r, problems[0]->NumRobots());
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

