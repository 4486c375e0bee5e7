// Classical policies: always feasible, reproducible, thread-count independent, and the
// published baseline figures on the authors' 200-task set.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "../test_support.h"
#include "mrta/io/scenario_io.h"
#include "mrta/eval/evaluate.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"

namespace mrta::sim {
namespace {

std::vector<std::shared_ptr<const Problem>> Problems(const std::vector<Scenario>& scenarios,
                                                     RuleSet rules, int robots = 0) {
  std::vector<std::shared_ptr<const Problem>> out;
  for (Scenario s : scenarios) {
    if (robots > 0) s.fleet.robots = robots;
    out.push_back(std::make_shared<const Problem>(std::move(s), rules));
  }
  return out;
}

std::vector<Scenario> Generated(const std::string& generator, int count, int tasks, int robots) {
  GeneratorSpec spec;
  spec.generator = generator;
  spec.count = count;
  spec.tasks = tasks;
  spec.fleet.robots = robots;
  return Generate(spec);
}

TEST(Policies, EveryPolicyFliesEveryGeneratorUnderBothRuleSets) {
  for (const std::string& generator : GeneratorNames()) {
    const auto scenarios = Generated(generator, 4, 120, 6);
    for (RuleSet rules : {RuleSet::kPaper, RuleSet::kAuthorsCode}) {
      for (const std::string& name : ClassicalPolicyNames()) {
        std::unique_ptr<Policy> policy = MakeClassicalPolicy(name);
        ASSERT_TRUE(policy);
        EXPECT_EQ(policy->Name(), name);
        EXPECT_FALSE(DescribeClassicalPolicy(name).empty());
        // Step() throws on an infeasible choice, so finishing proves feasibility.
        const auto records = eval::EvaluatePolicy(Problems(scenarios, rules), *policy, 5, 1);
        for (const MissionRecord& r : records) {
          EXPECT_LE(r.outcome.completed, r.outcome.tasks);
          EXPECT_GT(r.outcome.decisions, 0);
        }
      }
    }
  }
  EXPECT_EQ(MakeClassicalPolicy("no-such-policy"), nullptr);
}

TEST(Policies, ResultsDoNotDependOnTheThreadCount) {
  const auto problems = Problems(Generated("paper", 12, 100, 8), RuleSet::kPaper);
  for (const char* name : {"random", "feas-rnd", "slack"}) {
    std::unique_ptr<Policy> policy = MakeClassicalPolicy(name);
    const auto one = eval::EvaluatePolicy(problems, *policy, 9, 1);
    const auto two = eval::EvaluatePolicy(problems, *policy, 9, 2);
    const auto again = eval::EvaluatePolicy(problems, *policy, 9, 2);
    const auto other = eval::EvaluatePolicy(problems, *policy, 10, 2);
    bool anyDiffers = false;
    for (size_t i = 0; i < problems.size(); ++i) {
      ASSERT_EQ(one[i].decisions.size(), two[i].decisions.size());
      for (size_t k = 0; k < one[i].decisions.size(); ++k) {
        ASSERT_EQ(one[i].decisions[k].robot, two[i].decisions[k].robot);
        ASSERT_EQ(one[i].decisions[k].node, two[i].decisions[k].node);
      }
      EXPECT_EQ(one[i].outcome.distanceKm, two[i].outcome.distanceKm);
      EXPECT_EQ(two[i].outcome.distanceKm, again[i].outcome.distanceKm);
      anyDiffers |= one[i].outcome.distanceKm != other[i].outcome.distanceKm;
    }
    if (std::string(name) != "slack") {
      EXPECT_TRUE(anyDiffers) << name << " ignores its seed";
    }
  }
}

TEST(Policies, EdfChoosesTheEarliestDeadlineItCanMeet) {
  Scenario s;
  s.widthKm = s.heightKm = 10;
  s.depotX = s.depotY = 0;
  s.fleet = Fleet{1, 100, 10, 10};
  // Deadlines 0.05 (unreachable in time: 1 km takes 0.1 h), 0.5 and 0.3.
  s.tasks = {{1, 0, 0.05}, {0, 1, 0.5}, {0, 2, 0.3}};
  Mission m(std::make_shared<const Problem>(s, RuleSet::kPaper));
  Rng rng(1);
  EXPECT_EQ(MakeClassicalPolicy("edf")->Choose(m, rng), 3);
  EXPECT_EQ(MakeClassicalPolicy("nearest")->Choose(m, rng), 2);
  EXPECT_FALSE(ReachableInTime(m, 1));
  EXPECT_TRUE(ReachableInTime(m, 3));
}

TEST(Policies, AtTheDepotWithNothingReachableInTimeTheyStillFly) {
  Scenario s;
  s.widthKm = s.heightKm = 10;
  s.depotX = s.depotY = 0;
  s.fleet = Fleet{1, 100, 10, 10};
  s.tasks = {{1, 0, 0.05}, {0, 2, 0.1}};  // neither can be met; idling is not allowed
  Mission m(std::make_shared<const Problem>(s, RuleSet::kPaper));
  Rng rng(1);
  for (const std::string& name : ClassicalPolicyNames()) {
    const int k = MakeClassicalPolicy(name)->Choose(m, rng);
    EXPECT_TRUE(k == 1 || k == 2) << name << " chose " << k;
  }
}

struct Baseline {
  double completion;
  int full;
};

Summary EvalAuthors(const std::string& path, const std::string& policy, int robots) {
  const io::ScenarioFile file = io::LoadScenarios(path);
  const auto problems = Problems(file.scenarios, RuleSet::kPaper, robots);
  return Summarize(eval::EvaluatePolicy(problems, *MakeClassicalPolicy(policy), 1, 0));
}

// reference-notes.md: an independent implementation measured, paper rules, 20 UAVs:
// random 82 %, EDF 99.99 % (97/100 fully completed), nearest 99.0 % (13/100).
TEST(PublishedBaselines, Authors200With20Uavs) {
  MRTA_REQUIRE_SHARED(path, "data/authors/tasks200.jsonl");
  const Summary edf = EvalAuthors(path, "edf", 0);
  EXPECT_NEAR(edf.meanCompletionPct, 99.99, 0.01);
  EXPECT_EQ(edf.fullyCompleted, 97);
  const Summary nearest = EvalAuthors(path, "nearest", 0);
  EXPECT_NEAR(nearest.meanCompletionPct, 99.0, 0.1);
  EXPECT_EQ(nearest.fullyCompleted, 13);
  EXPECT_NEAR(EvalAuthors(path, "random", 0).meanCompletionPct, 82.0, 1.0);
}

// EDF 94.9 % with 10 UAVs (independent measurement); `slack` must beat it.
TEST(PublishedBaselines, SlackBeatsEdfWith10Uavs) {
  MRTA_REQUIRE_SHARED(path, "data/authors/tasks200.jsonl");
  const Summary edf = EvalAuthors(path, "edf", 10);
  EXPECT_NEAR(edf.meanCompletionPct, 94.9, 0.1);
  const Summary slack = EvalAuthors(path, "slack", 10);
  EXPECT_GT(slack.meanCompletionPct, edf.meanCompletionPct + 1.0);
  EXPECT_LT(slack.meanCost, edf.meanCost);
}

}  // namespace
}  // namespace mrta::sim
