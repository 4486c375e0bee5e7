// Dynamic missions (docs/rules.md#dynamic), one test per rule: releases, losses (before the
// start, cutting a leg to a task, after arrival), waiting and waking, the end, the cost,
// what a policy sees, the prefix property, the timeline and the file format.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "mrta/eval/evaluate.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"
#include "mrta/sim/timeline.h"

#include "line_scenario.h"

namespace mrta::sim {
namespace {

using test::Line;

std::shared_ptr<const Problem> P(const Scenario& s, RuleSet rules = RuleSet::kPaper) {
  return std::make_shared<const Problem>(s, rules);
}

/// Flies with EDF (a deterministic classical policy) to the end.
Mission Fly(const Scenario& s, RuleSet rules = RuleSet::kPaper) {
  Mission m(P(s, rules));
  auto edf = MakeClassicalPolicy("edf");
  Rng rng(1);
  FlyMission(m, *edf, rng);
  return m;
}

TEST(Dynamic, ScenarioFlagsAndValidation) {
  Scenario s = Line(2, {{1, 0, 5, 0}, {2, 0, 5, 0}});
  EXPECT_FALSE(s.Dynamic());
  s.tasks[1].releaseH = 1;
  EXPECT_TRUE(s.Dynamic());
  s.tasks[1].releaseH = 5;  // not before the deadline
  auto issues = Validate(s);
  ASSERT_TRUE(HasErrors(issues));
  EXPECT_EQ(issues[0].field, "tasks[1].release");
  s.tasks[1].releaseH = -1;
  EXPECT_EQ(Validate(s)[0].message, "must be >= 0 hours, got -1");
  s.tasks[1].releaseH = NAN;
  EXPECT_EQ(Validate(s)[0].field, "tasks[1].release");
  s.tasks[1].releaseH = 0;
  s.losses = {{2, 1.0}};
  EXPECT_EQ(Validate(s)[0].message, "robot 2 does not exist (the fleet has robots 0..1)");
  s.losses = {{1, 1.0}, {1, 2.0}};
  EXPECT_EQ(Validate(s)[0].message, "robot 1 is already lost in losses[0]");
  s.losses = {{1, -0.5}};
  EXPECT_EQ(Validate(s)[0].field, "losses[0].time");
  s.losses = {{1, 0.5}};
  EXPECT_FALSE(HasErrors(Validate(s)));
}

// Releases: unknown before rel_k (in no feasible set, Known false), active from rel_k.
TEST(Dynamic, AReleasedTaskIsUnknownUntilItsRelease) {
  const Scenario s = Line(1, {{1, 0, 9, 0}, {3, 0, 9, 2.5}});
  Mission m(P(s));
  EXPECT_FALSE(m.Known(2));
  EXPECT_TRUE(m.Known(1));
  EXPECT_FALSE(m.IsFeasible(2));
  EXPECT_NE(m.WhyInfeasible(2).find("not known yet (released at 2.5"), std::string::npos) << m.WhyInfeasible(2);
  m.Step(1);  // arrives at t = 1; task 2 still unknown, no other task: home
  EXPECT_DOUBLE_EQ(m.NowH(), 1.0);
  EXPECT_FALSE(m.IsFeasible(2));
  EXPECT_TRUE(m.IsFeasible(0));
  const int version = m.KnownVersion();
  m.Step(0);  // home at t = 2, then waits for the release at 2.5
  EXPECT_DOUBLE_EQ(m.NowH(), 2.0);
  EXPECT_TRUE(m.IsFeasible(0));
  EXPECT_EQ(m.FeasibleNodes().size(), 1u);
  m.Step(0);  // waits
  EXPECT_FALSE(m.Done());
  EXPECT_DOUBLE_EQ(m.NowH(), 2.5);  // woken at the release
  EXPECT_TRUE(m.Known(2));
  EXPECT_GT(m.KnownVersion(), version);
  EXPECT_TRUE(m.IsFeasible(2));
  m.Step(2);
  ASSERT_TRUE(m.Done());
  EXPECT_EQ(m.Completed(), 2);
  // The wait is the decision [0, 0] at the depot.
  ASSERT_EQ(m.Decisions().size(), 4u);
  EXPECT_EQ(m.Decisions()[2].node, 0);
  EXPECT_DOUBLE_EQ(m.Decisions()[2].timeH, 2.0);
  EXPECT_DOUBLE_EQ(m.DistanceKm(), 1 + 1 + 3 + 3);
}

// A task whose release leaves no robot able to reach it in time is missed; the cost
// counts every task of the scenario.
TEST(Dynamic, ALateReleaseIsMissedAndCounts) {
  const Scenario s = Line(1, {{1, 0, 9, 0}, {3, 0, 3.2, 3.0}});
  const Mission m = Fly(s);
  EXPECT_EQ(m.Completed(), 1);
  EXPECT_EQ(m.TaskOutcome(2), TaskState::kMissed);
  EXPECT_DOUBLE_EQ(m.Result().cost, 0.5);  // one of two missed
}

// Waiting robots decide again at the next availability event, by earliest time then index.
TEST(Dynamic, WaitingRobotsWakeAtTheReleaseInIndexOrder) {
  const Scenario s = Line(3, {{1, 0, 9, 0}, {2, 0, 9, 4.0}});
  Mission m(P(s));
  m.Step(1);  // robot 0 takes task 1
  EXPECT_EQ(m.Robot(), 1);
  m.Step(0);  // robot 1 waits
  EXPECT_EQ(m.Robot(), 2);
  EXPECT_TRUE(m.Waiting(1));
  m.Step(0);  // robot 2 waits
  EXPECT_EQ(m.Robot(), 0);
  EXPECT_DOUBLE_EQ(m.NowH(), 1.0);
  m.Step(0);  // robot 0 home at 2, then waits
  EXPECT_DOUBLE_EQ(m.NowH(), 2.0);
  m.Step(0);
  EXPECT_DOUBLE_EQ(m.NowH(), 4.0);  // the release
  EXPECT_EQ(m.Robot(), 0);          // all three woken at 4: the lowest index first
  m.Step(2);
  ASSERT_TRUE(m.Done());  // nothing left, nothing to come
  EXPECT_EQ(m.Completed(), 2);
}

// Losses at or before t = 0 remove the robot before the first decision.
TEST(Dynamic, ALossAtTheStartRemovesTheRobot) {
  Scenario s = Line(2, {{1, 0, 9, 0}, {2, 0, 9, 0}});
  s.losses = {{0, 0.0}};
  Mission m(P(s));
  EXPECT_TRUE(m.Lost(0));
  EXPECT_EQ(m.Robot(), 1);
  const Mission done = Fly(s);
  for (const Decision& d : done.Decisions()) EXPECT_EQ(d.robot, 1);
  EXPECT_EQ(done.Completed(), 2);
}

// A loss cuts the leg in flight: distance up to the loss, the task unvisited again and
// active (its deadline ahead), served by another robot; no final leg home for the lost.
TEST(Dynamic, ALossCutsTheLegAndFreesTheTask) {
  Scenario s = Line(2, {{4, 0, 9, 0}, {1, 0, 9, 0}});
  s.losses = {{0, 2.0}};
  Mission m(P(s));
  m.Step(1);  // robot 0 -> task 1 (x = 4), arrival 4
  m.Step(2);  // robot 1 -> task 2 (x = 1), arrival 1
  EXPECT_EQ(m.Robot(), 1);
  EXPECT_DOUBLE_EQ(m.NowH(), 1.0);
  EXPECT_EQ(m.Completed(), 2);  // as far as known now
  m.Step(0);                    // robot 1 home at 2; the loss at 2 frees task 1 first
  EXPECT_TRUE(m.Lost(0));
  EXPECT_DOUBLE_EQ(m.NowH(), 2.0);
  EXPECT_EQ(m.Robot(), 1);
  EXPECT_EQ(m.TaskOutcome(1), TaskState::kUnvisited);
  EXPECT_EQ(m.TaskRobot(1), -1);
  EXPECT_EQ(m.Completed(), 1);
  EXPECT_TRUE(m.IsFeasible(1));
  m.Step(1);
  ASSERT_TRUE(m.Done());
  EXPECT_EQ(m.Completed(), 2);
  // Robot 0 flew 2 km of its 4 km leg and no leg home; robot 1: 1 + 1 + 4 + 4 home.
  EXPECT_DOUBLE_EQ(m.robot(0).distanceKm, 2.0);
  EXPECT_DOUBLE_EQ(m.DistanceKm(), 2.0 + 10.0);
  const Timeline t(m);
  EXPECT_TRUE(t.PositionAt(0, 3.0).lost);
  EXPECT_DOUBLE_EQ(t.PositionAt(0, 3.0).x, 2.0);  // where it fell
  EXPECT_EQ(t.TaskStateAt(1, 1.5), TaskState::kAssigned);   // robot 0 on its way
  EXPECT_EQ(t.TaskStateAt(1, 2.5), TaskState::kAssigned);   // robot 1 on its way (left at 2)
  EXPECT_EQ(t.TaskStateAt(1, 7.0), TaskState::kCompleted);
}

// A cut visit whose deadline has passed at the loss is missed.
TEST(Dynamic, ALossAfterTheDeadlineMissesTheTask) {
  Scenario s = Line(2, {{4, 0, 1.5, 0}});
  s.losses = {{0, 2.0}};
  const Mission m = Fly(s);  // robot 0 flies to the task, late anyway; lost at 2
  EXPECT_EQ(m.TaskOutcome(1), TaskState::kMissed);
  EXPECT_EQ(m.Completed(), 0);
}

// A loss after its robot arrived changes nothing but its later decisions and leg home.
TEST(Dynamic, ALossAfterArrivalChangesNothingBefore) {
  Scenario s = Line(1, {{1, 0, 9, 0}, {3, 0, 9, 0}});
  s.losses = {{0, 1.5}};
  const Mission m = Fly(s);  // EDF: task 1 at t = 1 (both deadline 9, lower index), then task 2 ...
  EXPECT_TRUE(m.Done());
  EXPECT_TRUE(m.Lost(0));
  EXPECT_EQ(m.Completed(), 1);  // lost on the way to task 2, which no one else can serve
  EXPECT_EQ(m.TaskOutcome(2), TaskState::kUnvisited);
  EXPECT_DOUBLE_EQ(m.Result().cost, 0.5);
}

// The end: every robot lost ends the mission; a pending release keeps it open.
TEST(Dynamic, TheMissionEndsWhenEveryRobotIsLost) {
  Scenario s = Line(2, {{1, 0, 9, 0}, {2, 0, 9, 5.0}});
  s.losses = {{0, 0.5}, {1, 0.5}};
  const Mission m = Fly(s);
  EXPECT_TRUE(m.Done());
  EXPECT_EQ(m.Completed(), 0);
  EXPECT_DOUBLE_EQ(m.Result().cost, 1.0);
}

// What a policy sees: a task released after t changes no decision before t, so
// re-planning after adding a release reproduces the mission exactly up to it.
TEST(Dynamic, DecisionsBeforeAReleaseDoNotDependOnIt) {
  GeneratorSpec spec;
  spec.tasks = 60;
  spec.count = 1;
  spec.fleet.robots = 5;
  const Scenario base = Generate(spec)[0];
  for (const char* policy : {"edf", "nearest", "slack", "feas-rnd"}) {
    const Mission before = [&] {
      Mission m(P(base));
      Rng rng(3);
      FlyMission(m, *MakeClassicalPolicy(policy), rng);
      return m;
    }();
    Scenario added = base;
    const double at = 0.3;
    added.tasks.push_back({0.2, 0.7, 0.9, at});  // a victim reported at t = 0.3
    Mission after(P(added));
    Rng rng(3);
    FlyMission(after, *MakeClassicalPolicy(policy), rng);
    size_t same = 0;
    while (same < before.Decisions().size() && before.Decisions()[same].timeH < at) {
      ASSERT_LT(same, after.Decisions().size());
      EXPECT_EQ(before.Decisions()[same].robot, after.Decisions()[same].robot) << policy << " decision " << same;
      EXPECT_EQ(before.Decisions()[same].node, after.Decisions()[same].node) << policy << " decision " << same;
      ++same;
    }
    EXPECT_GT(same, 10u) << policy;
    bool served = false;
    for (const Decision& d : after.Decisions()) served = served || d.node == added.NumTasks();
    EXPECT_TRUE(served) << policy << ": a UAV flies to the reported victim";
  }
}

// Both rule sets apply releases the same way; authors-code keeps a freed expired task.
TEST(Dynamic, AuthorsCodeRulesKeepAFreedExpiredTask) {
  Scenario s = Line(2, {{4, 0, 1.5, 0}});
  s.losses = {{0, 2.0}};
  const Mission m = Fly(s, RuleSet::kAuthorsCode);
  EXPECT_TRUE(m.Done());
  EXPECT_EQ(m.TaskRobot(1), 1);  // robot 1 visits it after the loss (missed: late)
  EXPECT_EQ(m.TaskOutcome(1), TaskState::kMissed);
}

// A static scenario is untouched: the same decisions as before the dynamic rules.
TEST(Dynamic, StaticScenariosKnowEverythingAndLoseNothing) {
  GeneratorSpec spec;
  spec.tasks = 40;
  spec.count = 1;
  const Mission m = Fly(Generate(spec)[0]);
  for (int k = 1; k <= 40; ++k) EXPECT_TRUE(m.Known(k));
  for (int r = 0; r < m.NumRobots(); ++r) EXPECT_FALSE(m.Lost(r) || m.Waiting(r));
  EXPECT_EQ(m.KnownVersion(), 0);
}

// Files: release and losses round-trip; a static scenario's JSON has neither.
TEST(Dynamic, ReleasesAndLossesRoundTripThroughJson) {
  Scenario s = Line(2, {{1, 0, 9, 0}, {2, 0, 9, 0.25}});
  s.losses = {{1, 0.75}};
  const std::string json = io::ScenarioToJson(s);
  EXPECT_NE(json.find("\"release\":0.25"), std::string::npos) << json;
  EXPECT_NE(json.find("\"losses\":[{\"robot\":1,\"time\":0.75}]"), std::string::npos) << json;
  std::vector<std::string> warnings;
  const Scenario back = io::ParseScenario(json, "s.json", &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(io::ScenarioToJson(back), json);
  EXPECT_EQ(io::ScenarioToJson(Line(1, {{1, 0, 9, 0}})).find("release"), std::string::npos);
  try {
    io::ParseScenario(R"({"area":[1,1],"depot":[0,0],"fleet":{"robots":1,"range":4,"capacity":1,"speed":10},)"
                      R"("tasks":[{"x":0.5,"y":0.5,"deadline":0.5,"release":0.6}]})",
                      "bad.json", nullptr);
    ADD_FAILURE() << "a release after the deadline was accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(std::string(e.what()), "bad.json: tasks[0].release: must be before the deadline (0.5 h), got 0.6");
  }
}

}  // namespace
}  // namespace mrta::sim
