// The trainer's teacher-forced pass on dynamic missions (known_sets.h) against Eigen: every
// decision's distribution, taken on the encoding of the known set it was made on, equals
// the Eigen network's at that decision (which encodes the known tasks again whenever a
// task is reported), with reports and a lost UAV.
#include <gtest/gtest.h>

#include "known_sets.h"
#include "mrta/train/config.h"
#include "parity_support.h"
#include "problems.h"

namespace mrta {
namespace {

/// Dynamic flood scenarios: 60 victims, 4 UAVs, a third known at t = 0, a loss per mission
/// on average; report times rounded down to `waves` per hour (0: exact).
std::vector<std::shared_ptr<const sim::Problem>> DynamicProblems(int waves) {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = 60;
  spec.count = 4;
  spec.seed = 31;
  spec.fleet.robots = 4;
  spec.dynamic.knownShare = 0.35;
  spec.dynamic.lossesPerMission = 1.5;
  std::vector<std::shared_ptr<const sim::Problem>> problems;
  for (sim::Scenario& s : sim::Generate(spec)) {
    if (waves > 0) {
      for (sim::Task& t : s.tasks) t.releaseH = std::floor(t.releaseH * waves) / waves;
    }
    problems.push_back(std::make_shared<const sim::Problem>(std::move(s), sim::RuleSet::kPaper));
  }
  return problems;
}

TEST(DynamicParity, KnownSetPassMatchesEigenAtEveryDecision) {
  torch::NoGradGuard noGrad;
  for (int waves : {10, 0}) {
    SCOPED_TRACE("waves " + std::to_string(waves));
    const infer::ModelConfig config = ShippedPooledCam();
    infer::WeightFile weights = train::InitialWeights(config, 5);
    Sharpen(&weights, 3);
    const infer::Network eigen(weights);
    train::PolicyNet net(config);
    net->LoadWeights(weights);
    net->eval();
    const auto problems = DynamicProblems(waves);
    const train::RolloutBatch r = train::Rollout(eigen, problems, Sampled(7, 2, Record::kChoices));
    ASSERT_GT(r.knownSets, 2);
    const int b = r.missions, n = r.nodes, sets = r.knownSets;

    // The pass as the trainer takes it: each (mission, set) encoded, each set's decisions.
    const train::EncoderInputs in = train::KnownSetInputs(config, problems, r);
    const torch::Tensor nodesAll =
        torch::from_blob(const_cast<float*>(in.nodeFeatures.data()), {b * sets, n, 3}, torch::kFloat32);
    const torch::Tensor nb = torch::from_blob(const_cast<int64_t*>(in.neighbourIds.data()),
                                              {b * sets, n - 1, in.neighbours}, torch::kInt64);
    const torch::Tensor h = net->Encode(nodesAll, nb).view({b, sets, n, config.embed});
    const torch::Tensor known =
        torch::from_blob(const_cast<uint8_t*>(r.known.data()), {b, sets, n}, torch::kUInt8).to(torch::kBool);
    const torch::Tensor nodes = nodesAll.view({b, sets, n, 3}).select(1, 0);
    std::vector<train::RolloutBatch> parts;
    std::vector<torch::Tensor> logp;
    for (int g = 0; g < sets; ++g) {
      parts.push_back(train::KnownSetDecisions(r, g));
      const train::DecisionBatch d = train::RecordedDecisions(config, parts.back(), problems[0]->NumRobots());
      logp.push_back(parts.back().steps == 0
                         ? torch::Tensor()
                         : net->LogProbs(net->Precompute(h.select(1, g), nodes, known.select(1, g)), d).contiguous());
    }

    // Each mission again with Eigen: its recorded decisions, set by set, in order.
    double worst = 0;
    int lostSeen = 0, recorded = 0;
    for (int i = 0; i < b; ++i) {
      sim::Mission m(problems[i]);
      infer::Encoding enc;
      eigen.Encode(*problems[i], &enc);
      std::vector<float> lp;
      std::vector<int> next(sets, 0);  // the next decision of each set
      int row = 0;
      while (!m.Done()) {
        eigen.LogProbs(m, &enc, &lp);
        const infer::ActionSet& a = enc.Actions();
        if (a.size() < 2) {
          m.Step(a.Nodes()[0]);
          continue;
        }
        const size_t at = static_cast<size_t>(i) * r.steps + row++;
        const int g = r.knownSet[at];
        const int s = next[g]++;
        const size_t to = static_cast<size_t>(i) * parts[g].steps + s;
        ASSERT_EQ(parts[g].actions[to], r.actions[at]);
        for (int k = 0; k < n; ++k) ASSERT_EQ(r.known[(static_cast<size_t>(i) * sets + g) * n + k], m.Known(k) ? 1 : 0);
        const float* tp = logp[g].data_ptr<float>() + to * n;
        for (int k = 0; k < n; ++k) {
          if (a.Mask()[k]) worst = std::max(worst, std::fabs(static_cast<double>(lp[k]) - tp[k]));
        }
        for (int robot = 0; robot < m.NumRobots(); ++robot) lostSeen += m.Lost(robot);
        ++recorded;
        m.Step(static_cast<int>(r.actions[at]));
      }
    }
    EXPECT_GT(recorded, 100);
    EXPECT_GT(lostSeen, 0) << "no decision with a UAV lost: the test does not cover the pooled mask";
    EXPECT_LT(worst, kTolerance);
  }
}

// The mixture: dynamic batches are flood missions with reports on the waves, and a run
// without dynamic batches draws exactly the instances of a run without the keys.
TEST(DynamicMixture, LiveBatchesOnTheWavesAndStaticRunsUnchanged) {
  train::TrainConfig plain;
  plain.model.context = ContextKind::kPooled;
  plain.model.robots = 0;
  plain.tasksMin = 40, plain.tasksMax = 60, plain.robotsMin = 3, plain.robotsMax = 6;
  train::TrainConfig off = plain;
  off.dynamicKnown = 0.2, off.dynamicLosses = 2, off.dynamicWaves = 7;  // inert while dynamic_share = 0
  train::TrainConfig live = plain;
  ASSERT_EQ(live.Apply("dynamic_share=1\ndynamic_known=0.5\ndynamic_losses=1\ndynamic_waves=20\n"), "");
  int reported = 0, lost = 0;
  for (uint64_t stream = 0; stream < 3; ++stream) {
    const train::ProblemList a = train::MakeProblems(plain, stream, 4), b = train::MakeProblems(off, stream, 4);
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_FALSE(a[i]->Dynamic());
      const sim::Scenario &x = a[i]->scenario(), &y = b[i]->scenario();
      ASSERT_EQ(x.tasks.size(), y.tasks.size());
      EXPECT_EQ(x.fleet.robots, y.fleet.robots);
      EXPECT_EQ(x.depotX, y.depotX);
      for (size_t k = 0; k < x.tasks.size(); ++k) {
        EXPECT_EQ(x.tasks[k].x, y.tasks[k].x);
        EXPECT_EQ(x.tasks[k].deadlineH, y.tasks[k].deadlineH);
      }
    }
    for (const auto& p : train::MakeProblems(live, stream, 4)) {
      lost += static_cast<int>(p->scenario().losses.size());
      for (const sim::Task& t : p->scenario().tasks) {
        if (t.releaseH == 0) continue;
        ++reported;
        EXPECT_LT(t.releaseH, t.deadlineH);
        EXPECT_DOUBLE_EQ(t.releaseH * 20, std::round(t.releaseH * 20)) << t.releaseH;
      }
    }
  }
  EXPECT_GT(reported, 100);
  EXPECT_GT(lost, 0);
  // Checked like every key: CAM only, known generators, shares in range.
  train::TrainConfig am = plain;
  am.model.kind = ModelKind::kAm;
  EXPECT_NE(am.Apply("dynamic_share=0.5\n").find("CAM only"), std::string::npos);
  EXPECT_NE(train::TrainConfig(live).Apply("dynamic_generator=authors\n").find("not paper or flood"), std::string::npos);
  EXPECT_NE(train::TrainConfig(live).Apply("dynamic_known=1.5\n").find("dynamic_known"), std::string::npos);
  train::TrainConfig back;
  ASSERT_EQ(back.Apply(live.ToText()), "");
  EXPECT_EQ(back.ToText(), live.ToText());
  EXPECT_EQ(plain.ToText().find("dynamic_"), std::string::npos);
}

}  // namespace
}  // namespace mrta
