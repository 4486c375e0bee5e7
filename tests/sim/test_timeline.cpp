// The mission timeline for playback: legs, positions and task states at any time.
#include <gtest/gtest.h>

#include "mrta/sim/timeline.h"

namespace mrta::sim {
namespace {

Scenario Three() {
  Scenario s;
  s.widthKm = s.heightKm = 10;
  s.depotX = s.depotY = 0;
  s.fleet = Fleet{2, 100, 10, 10};
  // A (3, 4) 5 km, B (0, 1), C (0, 2); D (9, 9) expires at 0.05 unvisited.
  s.tasks = {{3, 4, 10}, {0, 1, 10}, {0, 2, 10}, {9, 9, 0.05}};
  return s;
}

TEST(Timeline, LegsPositionsAndStates) {
  Mission m(std::make_shared<const Problem>(Three(), RuleSet::kPaper));
  m.Step(1);  // robot 0 -> A, 0 .. 0.5
  m.Step(2);  // robot 1 -> B, 0 .. 0.1
  m.Step(3);  // robot 1 -> C, 0.1 .. 0.2; then the mission ends
  ASSERT_TRUE(m.Done());
  const Timeline tl(m);
  ASSERT_EQ(tl.Legs(0).size(), 2u);  // to A, then home
  ASSERT_EQ(tl.Legs(1).size(), 3u);  // B, C, home
  EXPECT_EQ(tl.Legs(0)[1].decision, -1);
  EXPECT_DOUBLE_EQ(tl.Legs(0)[1].arriveH, 1.0);  // 0.5 + 5 km home
  EXPECT_DOUBLE_EQ(tl.EndH(), 1.0);

  RobotPosition p = tl.PositionAt(0, 0.25);  // halfway to A
  EXPECT_TRUE(p.flying);
  EXPECT_DOUBLE_EQ(p.x, 1.5);
  EXPECT_DOUBLE_EQ(p.y, 2.0);
  p = tl.PositionAt(1, 0.15);  // halfway from B to C
  EXPECT_DOUBLE_EQ(p.y, 1.5);
  EXPECT_EQ(p.leg, 1);
  p = tl.PositionAt(1, 5.0);  // home
  EXPECT_FALSE(p.flying);
  EXPECT_EQ(p.x, 0.0);
  EXPECT_EQ(p.y, 0.0);

  EXPECT_EQ(tl.TaskStateAt(3, 0.05), TaskState::kUnvisited);  // C chosen at 0.1
  EXPECT_EQ(tl.TaskStateAt(3, 0.15), TaskState::kAssigned);
  EXPECT_EQ(tl.TaskStateAt(3, 0.2), TaskState::kCompleted);
  EXPECT_EQ(tl.TaskStateAt(1, 0.49), TaskState::kAssigned);
  EXPECT_EQ(tl.TaskStateAt(1, 0.5), TaskState::kCompleted);
  EXPECT_EQ(tl.TaskStateAt(4, 0.04), TaskState::kUnvisited);
  EXPECT_EQ(tl.TaskStateAt(4, 0.05), TaskState::kMissed);
  EXPECT_EQ(tl.TaskRobot(1), 0);
  EXPECT_EQ(tl.TaskRobot(4), -1);

  EXPECT_EQ(tl.DecisionsUpTo(0.0), 2);
  EXPECT_EQ(tl.DecisionsUpTo(0.1), 3);
}

TEST(Timeline, UnfinishedMissionHasNoFlightsHome) {
  Mission m(std::make_shared<const Problem>(Three(), RuleSet::kPaper));
  m.Step(1);
  const Timeline tl(m);
  EXPECT_EQ(tl.Legs(0).size(), 1u);
  EXPECT_EQ(tl.Legs(1).size(), 0u);
  EXPECT_EQ(tl.PositionAt(1, 0.3).leg, -1);
  EXPECT_DOUBLE_EQ(tl.EndH(), 0.5);
}

}  // namespace
}  // namespace mrta::sim
