// The search on dynamic missions (docs/search.md#dynamic-missions): a search from a state,
// the search policy re-planning on the known part of the mission at each release or loss,
// never seeing the future, deterministic on every thread count, and not worse than greedy.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "mrta/eval/evaluate.h"
#include "mrta/infer/policy.h"
#include "mrta/infer/search.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/restrict.h"

namespace mrta {
namespace {

const std::string kCam = std::string(MRTA_SOURCE_DIR) + "/assets/policies/cam-pooled.bin";

/// Dynamic flood missions: `tasks` victims, half reported during the mission, `losses`
/// UAVs lost per mission on average.
std::vector<std::shared_ptr<const sim::Problem>> Floods(int count, int tasks, int robots, double losses,
                                                        uint64_t seed = 2407) {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = tasks;
  spec.count = count;
  spec.seed = seed;
  spec.fleet.robots = robots;
  spec.dynamic.knownShare = 0.5;
  spec.dynamic.lossesPerMission = losses;
  std::vector<std::shared_ptr<const sim::Problem>> out;
  for (const sim::Scenario& s : sim::GenerateFlood(spec)) {
    out.push_back(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  }
  return out;
}

infer::SearchOptions Rollouts(int k) {
  infer::SearchOptions o;
  o.budget.kind = infer::SearchBudget::Kind::kRollouts;
  o.budget.rollouts = k;
  return o;
}

double MeanCost(const std::vector<sim::MissionRecord>& records) {
  double total = 0;
  for (const auto& r : records) total += r.outcome.cost;
  return total / static_cast<double>(records.size());
}

TEST(SearchFromState, StartsAtTheStateAndKeepsItsDecisions) {
  const auto problem = Floods(1, 60, 4, 1.0)[0];
  auto slack = sim::MakeClassicalPolicy("slack");
  sim::Mission real(problem);
  sim::Rng rng(1);
  slack->Begin(real, rng);
  for (int i = 0; i < 25; ++i) real.Step(slack->Choose(real, rng));
  const sim::KnownMission known = sim::RestrictToKnown(real);
  const auto guide = infer::MakeNetworkGuide(infer::Network::Load(kCam), "cam");
  infer::Search search(known.mission, *guide, Rollouts(20), 5);
  search.Run();
  const infer::SearchBest& best = search.Best();
  ASSERT_GT(best.decisions.size(), known.mission.Decisions().size());
  for (size_t d = 0; d < known.mission.Decisions().size(); ++d) {
    EXPECT_EQ(best.decisions[d].robot, known.mission.Decisions()[d].robot);
    EXPECT_EQ(best.decisions[d].node, known.mission.Decisions()[d].node);
  }
  // The plan is exact on the known part, flown from its state.
  sim::Mission again = known.mission;
  EXPECT_EQ(infer::FlyPlanFrom(again, best.decisions, known.mission.Decisions().size()).cost, best.outcome.cost);
  EXPECT_EQ(again.Decisions().size(), best.decisions.size());
  sim::Mission done = known.mission;
  while (!done.Done()) done.Step(done.FeasibleNodes()[0]);
  EXPECT_THROW(infer::Search(done, *guide, Rollouts(4), 1), std::invalid_argument);
}

TEST(DynamicSearch, DeterministicForASeedAndTheSameOnEveryThreadCount) {
  // objective=cost, so that plans differ from greedy's and the seed matters.
  const auto problems = Floods(4, 50, 4, 1.0);
  std::unique_ptr<sim::Policy> policy = infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=12,objective=cost");
  const auto one = eval::EvaluatePolicy(problems, *policy, 5, 1);
  const auto two = eval::EvaluatePolicy(problems, *policy, 5, 2);
  const auto again = eval::EvaluatePolicy(problems, *policy, 5, 2);
  const auto other = eval::EvaluatePolicy(problems, *policy, 6, 2);
  int differs = 0;
  for (size_t i = 0; i < problems.size(); ++i) {
    ASSERT_TRUE(problems[i]->Dynamic());
    EXPECT_EQ(one[i].outcome.cost, two[i].outcome.cost);
    EXPECT_EQ(one[i].outcome.distanceKm, again[i].outcome.distanceKm);
    ASSERT_EQ(one[i].decisions.size(), two[i].decisions.size());
    for (size_t d = 0; d < one[i].decisions.size(); ++d) {
      EXPECT_EQ(one[i].decisions[d].robot, two[i].decisions[d].robot);
      EXPECT_EQ(one[i].decisions[d].node, two[i].decisions[d].node);
    }
    differs += one[i].decisions.size() != other[i].decisions.size() || one[i].outcome.distanceKm != other[i].outcome.distanceKm;
  }
  EXPECT_GT(differs, 0) << "the seed changes nothing";
}

TEST(DynamicSearch, DecisionsBeforeAReleaseDoNotDependOnIt) {
  // Rules 12.8 for the search policy: move the last-reported victim elsewhere (and change
  // its deadline); every decision before its release is the same.
  for (const auto& problem : Floods(3, 50, 4, 1.0, 11)) {
    const sim::Problem& p = *problem;
    ASSERT_FALSE(p.ByRelease().empty());
    const int last = p.ByRelease().back();
    sim::Scenario moved = p.scenario();
    sim::Task& t = moved.tasks[last - 1];
    t.x = moved.widthKm - t.x;
    t.y = moved.heightKm - t.y;
    t.deadlineH = std::min(0.999, t.deadlineH + 0.05);
    const auto other = std::make_shared<const sim::Problem>(moved, p.rules());
    std::unique_ptr<sim::Policy> policy = infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=10,objective=cost");
    const auto a = eval::EvaluatePolicy({problem}, *policy, 3, 1);
    const auto b = eval::EvaluatePolicy({other}, *policy, 3, 1);
    size_t before = 0;
    for (size_t d = 0; d < a[0].decisions.size() && d < b[0].decisions.size(); ++d) {
      if (!(a[0].decisions[d].timeH < p.ReleaseH(last))) break;
      EXPECT_EQ(a[0].decisions[d].robot, b[0].decisions[d].robot) << "decision " << d;
      EXPECT_EQ(a[0].decisions[d].node, b[0].decisions[d].node) << "decision " << d;
      ++before;
    }
    EXPECT_GT(before, 10u);
  }
}

TEST(DynamicSearch, OneGreedyRolloutPerPlanIsTheGreedyPolicy) {
  // The known part is the mission as the network sees it: one greedy rollout per plan, in
  // the scenario's own frame, flies exactly what greedy decoding flies.
  const auto problems = Floods(3, 50, 4, 1.0);
  std::unique_ptr<sim::Policy> greedy = infer::MakeNetworkPolicyFromSpec("cam:" + kCam);
  std::unique_ptr<sim::Policy> one =
      infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=1,sym=1,starts=0,improve=none");
  const auto g = eval::EvaluatePolicy(problems, *greedy, 2, 2);
  const auto o = eval::EvaluatePolicy(problems, *one, 2, 2);
  for (size_t i = 0; i < problems.size(); ++i) {
    EXPECT_EQ(g[i].outcome.cost, o[i].outcome.cost);
    EXPECT_EQ(g[i].outcome.distanceKm, o[i].outcome.distanceKm);
    ASSERT_EQ(g[i].decisions.size(), o[i].decisions.size());
    for (size_t d = 0; d < g[i].decisions.size(); ++d) EXPECT_EQ(g[i].decisions[d].node, o[i].decisions[d].node);
  }
}

TEST(DynamicSearch, ReplansAndDoesNotLoseToGreedyOnAverage) {
  // Dynamic floods within the network's training range (100 victims, half reported later,
  // 5 UAVs, a loss on average): 8 rollouts per plan against greedy decoding, on the
  // original scenario (EvaluatePolicy flies every decision through the simulator, which
  // refuses any the rules do not allow). A fixed set: the rollout budget is deterministic.
  // The default objective on a dynamic mission (served: greedy's plan unless another serves
  // more known victims) and objective=cost (the known part's cost, distance included).
  const auto problems = Floods(6, 100, 5, 1.0);
  std::unique_ptr<sim::Policy> greedy = infer::MakeNetworkPolicyFromSpec("cam:" + kCam);
  std::unique_ptr<sim::Policy> served = infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=8");
  std::unique_ptr<sim::Policy> cost = infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=8,objective=cost");
  const auto g = eval::EvaluatePolicy(problems, *greedy, 1, 2);
  const auto s = eval::EvaluatePolicy(problems, *served, 1, 2);
  const auto c = eval::EvaluatePolicy(problems, *cost, 1, 2);
  int differ = 0;
  for (size_t i = 0; i < problems.size(); ++i) {
    differ += g[i].decisions.size() != c[i].decisions.size() || g[i].outcome.distanceKm != c[i].outcome.distanceKm;
  }
  EXPECT_GT(differ, 0) << "the re-plans search nothing";
  EXPECT_LE(MeanCost(s), MeanCost(g));
  EXPECT_LE(MeanCost(c), MeanCost(g));
}

TEST(DynamicSearch, ABudgetSweepRefusesDynamicMissions) {
  const auto guide = infer::MakeSlackGuide();
  EXPECT_THROW(infer::SweepBudgets(Floods(1, 30, 3, 0.0), *guide, Rollouts(4), {0.01}, 1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace mrta
