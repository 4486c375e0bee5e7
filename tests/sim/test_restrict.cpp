// The known part of a dynamic mission (mrta/sim/restrict.h, docs/rules.md#dynamic 12.8):
// the unknown tasks absent, the losses so far only, the real mission's state reproduced,
// and the same decisions keeping both in step until the next event.
#include <gtest/gtest.h>

#include <memory>

#include "mrta/sim/generators.h"
#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"
#include "mrta/sim/restrict.h"

#include "line_scenario.h"

namespace mrta::sim {
namespace {

using test::Line;

std::vector<std::shared_ptr<const Problem>> Floods(int count, double losses, int robots, RuleSet rules) {
  GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = 60;
  spec.count = count;
  spec.seed = 2407;
  spec.fleet.robots = robots;
  spec.dynamic.knownShare = 0.5;
  spec.dynamic.lossesPerMission = losses;
  std::vector<std::shared_ptr<const Problem>> out;
  for (const Scenario& s : GenerateFlood(spec)) out.push_back(std::make_shared<const Problem>(s, rules));
  return out;
}

int LostCount(const Mission& m) {
  int n = 0;
  for (int r = 0; r < m.NumRobots(); ++r) n += m.Lost(r);
  return n;
}

TEST(RestrictToKnown, HoldsOnlyTheKnownTasksAndThePastLosses) {
  // Tasks 1 and 3 known at the start, 2 released at 1 h, 4 at 3 h; robot 1 lost at 1.5 h
  // on its way to task 3 (reached at 3 h), which the loss frees; robot 2 lost at 5 h.
  Scenario s = Line(3, {{1, 0, 9, 0}, {2, 0, 9, 1}, {3, 0, 9, 0}, {4, 0, 9, 3}});
  s.losses = {{1, 1.5}, {2, 5}};
  Mission real(std::make_shared<const Problem>(s, RuleSet::kPaper));
  const KnownMission start = RestrictToKnown(real);
  ASSERT_EQ(start.problem->NumTasks(), 2);
  EXPECT_EQ(start.toOriginal, (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(start.toRestricted, (std::vector<int>{0, 1, -1, 2, -1}));
  EXPECT_TRUE(start.problem->scenario().losses.empty());
  EXPECT_TRUE(start.problem->Dynamic());  // open until now: robots with nothing to do wait
  EXPECT_EQ(start.problem->OpenUntilH(), 0.0);
  real.Step(1);  // robot 0 to task 1 (arrives 1 h)
  real.Step(3);  // robot 1 to task 3 (would arrive 3 h; lost at 1.5 h)
  real.Step(0);  // robot 2: nothing left, waits
  // t = 1: robot 0 decides, task 2 is known now.
  ASSERT_DOUBLE_EQ(real.NowH(), 1.0);
  KnownMission at1 = RestrictToKnown(real);
  EXPECT_EQ(at1.toOriginal, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_TRUE(at1.problem->scenario().losses.empty());
  EXPECT_EQ(CompareKnownState(at1.mission, real, at1.toOriginal), "");
  real.Step(2);  // robot 0 to task 2 (arrives 2 h); robot 2 woke at 1 h and decides at 1 h
  real.Step(0);
  // The loss at 1.5 h frees task 3: robot 2 (waiting at the depot) wakes and decides then.
  ASSERT_DOUBLE_EQ(real.NowH(), 1.5);
  ASSERT_TRUE(real.Lost(1));
  const KnownMission at15 = RestrictToKnown(real);
  ASSERT_EQ(at15.problem->scenario().losses.size(), 1u);
  EXPECT_EQ(at15.problem->scenario().losses[0].robot, 1);  // robot 2's loss at 5 h is the future
  EXPECT_EQ(at15.mission.TaskOutcome(at15.toRestricted[3]), TaskState::kUnvisited);
  EXPECT_TRUE(at15.mission.IsFeasible(at15.toRestricted[3]));
  EXPECT_DOUBLE_EQ(at15.mission.robot(1).distanceKm, 1.5);  // the cut leg
  EXPECT_EQ(CompareKnownState(at15.mission, real, at15.toOriginal), "");
}

TEST(RestrictToKnown, RefusesAFinishedMissionAndOneThatKnowsNothing) {
  Scenario s = Line(1, {{1, 0, 9, 2}});
  Mission real(std::make_shared<const Problem>(s, RuleSet::kPaper));
  EXPECT_THROW(RestrictToKnown(real), std::invalid_argument);  // nothing known at t = 0
  real.Step(0);  // waits for the release
  ASSERT_DOUBLE_EQ(real.NowH(), 2.0);
  EXPECT_EQ(RestrictToKnown(real).problem->NumTasks(), 1);
  real.Step(1);
  while (!real.Done()) real.Step(real.FeasibleNodes()[0]);
  EXPECT_THROW(RestrictToKnown(real), std::invalid_argument);
}

TEST(RestrictToKnown, TheStateIsTheRealOneAndStaysSoUntilTheNextEvent) {
  // Dynamic flood missions (half the victims reported later), with and without losses,
  // under both rule sets, flown by slack: at every decision after an event the known part
  // is built (which compares the states itself) and then flown with the same decisions as
  // the real mission, state compared at each, until the next release or loss.
  int checked = 0, withLoss = 0;
  for (RuleSet rules : {RuleSet::kPaper, RuleSet::kAuthorsCode}) {
    for (double losses : {0.0, 2.0}) {
      for (const auto& problem : Floods(3, losses, 4, rules)) {
        ASSERT_TRUE(problem->Dynamic());
        auto slack = MakeClassicalPolicy("slack");
        Rng rng(3);
        Mission real(problem);
        slack->Begin(real, rng);
        int version = -1, lost = -1;
        std::unique_ptr<KnownMission> known;
        while (!real.Done()) {
          const bool event = real.KnownVersion() != version || LostCount(real) != lost;
          if (event) {
            version = real.KnownVersion();
            lost = LostCount(real);
            known = std::make_unique<KnownMission>(RestrictToKnown(real));
            ++checked;
            withLoss += lost > 0;
            // No unknown task and no future loss in it.
            for (int k = 1; k < known->problem->NumNodes(); ++k) ASSERT_TRUE(real.Known(known->toOriginal[k]));
            ASSERT_EQ(static_cast<int>(known->problem->scenario().losses.size()), lost);
          } else if (!known->mission.Done()) {
            ASSERT_EQ(CompareKnownState(known->mission, real, known->toOriginal), "") << "decision " << real.Decisions().size();
          }
          const int node = slack->Choose(real, rng);
          if (!known->mission.Done()) known->mission.Step(known->toRestricted[node]);
          real.Step(node);
        }
      }
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(withLoss, 5);
}

}  // namespace
}  // namespace mrta::sim
