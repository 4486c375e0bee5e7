// Test-time search (docs/search.md): the symmetries of the square, flying a plan back on
// the original scenario, determinism, anytime improvement, the search policy and specs.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <utility>
#include <string>

#include "mrta/eval/evaluate.h"
#include "mrta/infer/policy.h"
#include "mrta/infer/search.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/symmetry.h"

namespace mrta {
namespace {

const std::string kCam = std::string(MRTA_SOURCE_DIR) + "/assets/policies/cam-pooled.bin";

/// Small but tight missions: 40 tasks, 2 UAVs (some tasks are missed), seed `seed`.
std::vector<std::shared_ptr<const sim::Problem>> Problems(int count, uint64_t seed = 7, int robots = 2) {
  sim::GeneratorSpec spec;
  spec.tasks = 40;
  spec.count = count;
  spec.seed = seed;
  spec.fleet.robots = robots;
  std::vector<std::shared_ptr<const sim::Problem>> out;
  for (const sim::Scenario& s : sim::GeneratePaper(spec)) out.push_back(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  return out;
}

std::unique_ptr<infer::Guide> CamGuide() { return infer::MakeNetworkGuide(infer::Network::Load(kCam), "cam"); }

infer::SearchOptions Rollouts(int k) {
  infer::SearchOptions o;
  o.budget.kind = infer::SearchBudget::Kind::kRollouts;
  o.budget.rollouts = k;
  return o;
}

TEST(Symmetry, EachMapsTheAreaOntoItselfAndKeepsDistances) {
  sim::Scenario s = Problems(1)[0]->scenario();
  s.widthKm = 2.0;  // a rectangle: the swapping symmetries swap its sides
  for (sim::Task& t : s.tasks) t.x *= 2.0;
  s.depotX *= 2.0;
  std::set<std::pair<double, double>> images;
  for (int g = 0; g < sim::kSquareSymmetries; ++g) {
    const sim::Scenario t = sim::TransformScenario(s, g);
    EXPECT_FALSE(sim::HasErrors(sim::Validate(t))) << g;
    EXPECT_EQ(t.widthKm, (g & 4) ? 1.0 : 2.0);
    for (int i = 0; i < s.NumTasks(); ++i) {
      const double d0 = std::hypot(s.tasks[i].x - s.depotX, s.tasks[i].y - s.depotY);
      const double d1 = std::hypot(t.tasks[i].x - t.depotX, t.tasks[i].y - t.depotY);
      EXPECT_NEAR(d0, d1, 1e-12);
      EXPECT_EQ(t.tasks[i].deadlineH, s.tasks[i].deadlineH);
    }
    images.insert({t.tasks[0].x, t.tasks[0].y});
  }
  // Applying a flip twice is the identity; the 8 images of a generic point differ.
  EXPECT_NEAR(sim::TransformScenario(sim::TransformScenario(s, 1), 1).tasks[3].x, s.tasks[3].x, 1e-15);
  EXPECT_EQ(images.size(), 8u);
  EXPECT_THROW(sim::TransformScenario(s, 8), std::invalid_argument);
}

TEST(Symmetry, TheNetworkIsNotInvariant) {
  // If it were, the symmetries would only repeat the same rollout.
  const auto problem = Problems(1)[0];
  const auto network = infer::Network::Load(kCam);
  std::vector<float> a, b;
  infer::Encoding ea, eb;
  const sim::Problem flipped(sim::TransformScenario(problem->scenario(), 5), problem->rules());
  network->Encode(*problem, &ea);
  network->Encode(flipped, &eb);
  network->LogProbs(sim::Mission(problem), &ea, &a);
  network->LogProbs(sim::Mission(std::make_shared<const sim::Problem>(flipped)), &eb, &b);
  double diff = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    if (std::isfinite(a[k])) diff += std::abs(a[k] - b[k]);
  }
  EXPECT_GT(diff, 1e-3);
}

TEST(FlyPlan, ReplaysAMissionExactlyAndRepairsARefusedNode) {
  const auto problem = Problems(1)[0];
  std::unique_ptr<sim::Policy> slack = sim::MakeClassicalPolicy("slack");
  sim::Mission m(problem);
  sim::Rng rng(1);
  const sim::Outcome flown = sim::FlyMission(m, *slack, rng);
  sim::Mission again(problem);
  const sim::Outcome replayed = infer::FlyPlan(again, m.Decisions());
  EXPECT_EQ(replayed.cost, flown.cost);
  EXPECT_EQ(again.Decisions().size(), m.Decisions().size());
  // A plan that visits a task twice: the second visit is refused and skipped.
  std::vector<sim::Decision> twice = m.Decisions();
  twice.insert(twice.begin() + 1, twice[0]);
  sim::Mission repaired(problem);
  EXPECT_NO_THROW(infer::FlyPlan(repaired, twice));
  EXPECT_TRUE(repaired.Done());
}

TEST(Search, FirstRolloutIsTheGreedyPolicyAndItOnlyImproves) {
  const auto problems = Problems(3);
  const auto guide = CamGuide();
  std::unique_ptr<sim::Policy> greedy = infer::MakeNetworkPolicyFromSpec("cam:" + kCam);
  int improvedSomewhere = 0;
  for (const auto& problem : problems) {
    infer::Search search(problem, *guide, Rollouts(40), 3);
    ASSERT_TRUE(search.Step());
    sim::Mission m(problem);
    sim::Rng rng(0);
    EXPECT_EQ(search.Best().outcome.cost, sim::FlyMission(m, *greedy, rng).cost);
    double last = search.Best().outcome.cost;
    while (search.Step()) {
      EXPECT_LE(search.Best().outcome.cost, last);
      last = search.Best().outcome.cost;
    }
    EXPECT_EQ(search.Rollouts(), 40);
    EXPECT_FALSE(search.Step());
    improvedSomewhere += search.Best().outcome.cost < m.Result().cost;
    // The best plan is exact on the original scenario.
    sim::Mission check(problem);
    EXPECT_EQ(infer::FlyPlan(check, search.Best().decisions).cost, search.Best().outcome.cost);
  }
  EXPECT_GT(improvedSomewhere, 0) << "40 rollouts never beat greedy on tight missions";
}

TEST(Search, DeterministicForASeedAndTheSameOnEveryThreadCount) {
  const auto problems = Problems(4);
  std::unique_ptr<sim::Policy> policy = infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=40");
  const auto one = eval::EvaluatePolicy(problems, *policy, 5, 1);
  const auto two = eval::EvaluatePolicy(problems, *policy, 5, 2);
  const auto other = eval::EvaluatePolicy(problems, *policy, 6, 2);
  int differs = 0;
  for (size_t i = 0; i < problems.size(); ++i) {
    EXPECT_EQ(one[i].outcome.cost, two[i].outcome.cost);
    ASSERT_EQ(one[i].decisions.size(), two[i].decisions.size());
    for (size_t d = 0; d < one[i].decisions.size(); ++d) EXPECT_EQ(one[i].decisions[d].node, two[i].decisions[d].node);
    differs += one[i].decisions.size() != other[i].decisions.size() || one[i].outcome.cost != other[i].outcome.cost ||
               one[i].outcome.distanceKm != other[i].outcome.distanceKm;
  }
  EXPECT_GT(differs, 0) << "the seed changes nothing";
}

TEST(Search, EveryImprovementRunsAndBeamSearchExpands) {
  const auto problem = Problems(1)[0];
  const auto guide = CamGuide();
  using Improve = infer::SearchOptions::Improve;
  for (Improve improve : {Improve::kNone, Improve::kBranch, Improve::kSample, Improve::kBeam}) {
    infer::SearchOptions o = Rollouts(30);
    o.improve = improve;
    o.starts = 3;
    infer::Search search(problem, *guide, o, 1);
    search.Run();
    // none stops after the 8 symmetries and 3 starts.
    EXPECT_EQ(search.Rollouts(), improve == Improve::kNone ? 11 : 30);
    sim::Mission check(problem);
    EXPECT_EQ(infer::FlyPlan(check, search.Best().decisions).cost, search.Best().outcome.cost);
  }
}

TEST(Search, OverSlackStartsFromSlack) {
  const auto problem = Problems(1)[0];
  std::unique_ptr<sim::Policy> slack = sim::MakeClassicalPolicy("slack");
  sim::Mission m(problem);
  sim::Rng rng(0);
  const double slackCost = sim::FlyMission(m, *slack, rng).cost;
  const auto guide = infer::MakeSlackGuide();
  infer::Search search(problem, *guide, Rollouts(30), 1);
  ASSERT_TRUE(search.Step());
  EXPECT_EQ(search.Best().outcome.cost, slackCost);
  search.Run();
  EXPECT_LE(search.Best().outcome.cost, slackCost);
  std::unique_ptr<sim::Policy> spec = infer::MakeClassicalSearchFromSpec("slack,search=30");
  ASSERT_NE(spec, nullptr);
  sim::Mission flown(problem);
  sim::Rng r2 = sim::Rng::ForStream(1, 0);
  EXPECT_LE(sim::FlyMission(flown, *spec, r2).cost, slackCost);
}

TEST(Search, TimeBudgetAndSweepStopInTime) {
  const auto problems = Problems(2);
  const auto guide = CamGuide();
  infer::SearchOptions o;
  o.budget.kind = infer::SearchBudget::Kind::kSeconds;
  o.budget.seconds = 0.05;
  infer::Search search(problems[0], *guide, o, 1);
  search.Run();
  EXPECT_GE(search.Seconds(), 0.05);
  EXPECT_LT(search.Seconds(), 0.5);
  const auto points = infer::SweepBudgets(problems, *guide, o, {0.01, 0.04}, 1, 2);
  ASSERT_EQ(points.size(), 2u);
  for (const auto& p : points) {
    ASSERT_EQ(p.size(), 2u);
    EXPECT_LE(p[1].outcome.cost, p[0].outcome.cost);
    EXPECT_GE(p[1].rollouts, p[0].rollouts);
  }
  EXPECT_THROW(infer::SweepBudgets(problems, *guide, o, {0.1, 0.05}, 1, 1), std::invalid_argument);
}

/// Two UAVs at a depot in one corner, 8 tasks beside it due soon (one UAV serves them all
/// in time), and task 9 in the far corner with a deadline just after a straight flight
/// there: only a first move from the depot serves it, and greedy flies both UAVs to the
/// near tasks first.
std::shared_ptr<const sim::Problem> FarCornerProblem() {
  sim::Scenario s;
  s.depotX = s.depotY = 0.9;
  s.fleet.robots = 2;
  for (int i = 0; i < 8; ++i) s.tasks.push_back({0.8 + 0.02 * i, 0.75 + 0.03 * (i % 3), 0.06, 0.0});
  const double far = std::hypot(0.85, 0.85) / s.fleet.speedKmh;
  s.tasks.push_back({0.05, 0.05, far + 0.002, 0.0});
  return std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper);
}

TEST(Search, ARepairForcesAnUnservedTaskWhereItCanStillBeReached) {
  const auto problem = FarCornerProblem();
  const auto guide = CamGuide();
  infer::SearchOptions o = Rollouts(2);
  o.symmetries = 1;
  o.starts = 0;
  o.improve = infer::SearchOptions::Improve::kNone;
  infer::Search greedy(problem, *guide, o, 1);
  greedy.Run();
  ASSERT_EQ(greedy.Rollouts(), 1);
  ASSERT_LT(greedy.Best().outcome.completed, 9) << "greedy serves the far task: the test shows nothing";
  // Every branching rollout a repair: the second rollout forces task 9 at a first move.
  o.improve = infer::SearchOptions::Improve::kBranch;
  o.repair = 1.0;
  infer::Search repaired(problem, *guide, o, 1);
  repaired.Run();
  EXPECT_EQ(repaired.Rollouts(), 2);
  EXPECT_EQ(repaired.Best().outcome.completed, 9);
  EXPECT_EQ(repaired.Best().rollout, 2);
  sim::Mission check(problem);
  EXPECT_EQ(infer::FlyPlan(check, repaired.Best().decisions).cost, repaired.Best().outcome.cost);
}

TEST(SearchSpec, ParsesAndRefuses) {
  EXPECT_NE(infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=1s,sym=4,starts=2,improve=sample,t=0.5"), nullptr);
  EXPECT_NE(infer::MakeNetworkPolicyFromSpec("cam:" + kCam + ",search=8,beam=2x3"), nullptr);
  const infer::SearchSpec s = infer::ParseSearchSpec("cam:" + kCam + ",search=0.3s,sym=2,repair=0.25");
  EXPECT_DOUBLE_EQ(s.options.repair, 0.25);
  const std::string repairSpec = "cam:/x/y.bin,search=1s,repair=0.25";
  EXPECT_EQ(infer::ParseNetworkSpec(repairSpec)->ToText(), repairSpec);
  EXPECT_EQ(s.options.budget.kind, infer::SearchBudget::Kind::kSeconds);
  EXPECT_DOUBLE_EQ(s.options.budget.seconds, 0.3);
  EXPECT_EQ(s.options.symmetries, 2);
  for (const std::string bad : {",search=0", ",search=-1s", ",search=1.5", ",sym=9,search=1", ",sym=2",
                                ",search=1,improve=foo", ",search=1,beam=0x2",
                                ",search=1,repair=1.5", ",repair=0.5"}) {
    EXPECT_THROW(infer::MakeNetworkPolicyFromSpec("cam:" + kCam + bad), std::invalid_argument) << bad;
  }
  EXPECT_THROW(infer::MakeClassicalSearchFromSpec("edf,search=1"), std::invalid_argument);
  EXPECT_THROW(infer::MakeClassicalSearchFromSpec("slack,best=4"), std::invalid_argument);
  EXPECT_EQ(infer::MakeClassicalSearchFromSpec("slack"), nullptr);
  EXPECT_THROW(infer::ParseSearchSpec("cam:" + kCam + ",best=4"), std::invalid_argument);
}

}  // namespace
}  // namespace mrta
