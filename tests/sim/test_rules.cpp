// One test per rule of docs/rules.md, on hand-computed scenarios. Coordinates are
// chosen so that distances and times are exact binary fractions where equality matters.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "mrta/sim/batch.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/mission.h"

// Counts heap allocations, to check that stepping allocates nothing.
static std::atomic<long> g_allocations{0};
// NOLINTBEGIN: replacing the global allocator is the point here.
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// NOLINTEND

namespace mrta::sim {
namespace {

Scenario Make(int robots, double rangeKm, int capacity, std::vector<Task> tasks) {
  Scenario s;
  s.widthKm = s.heightKm = 10.0;
  s.depotX = s.depotY = 0.0;
  s.fleet = Fleet{robots, rangeKm, capacity, 10.0};
  s.tasks = std::move(tasks);
  return s;
}

Mission Fly(const Scenario& s, RuleSet rules = RuleSet::kPaper) {
  return Mission(std::make_shared<const Problem>(s, rules));
}

TEST(Rules, EarliestArrivalDecidesTiesToLowestIndex) {
  // A at distance 5, B at 1, C at 2 (from B: 1).
  Mission m = Fly(Make(2, 100, 10, {{3, 4, 10}, {0, 1, 10}, {0, 2, 10}}));
  EXPECT_EQ(m.Robot(), 0);  // all at the depot at t = 0: the lowest index first
  EXPECT_EQ(m.NowH(), 0.0);
  m.Step(1);                // robot 0 -> A, arrives 0.5
  EXPECT_EQ(m.Robot(), 1);  // robot 1 still at t = 0
  EXPECT_EQ(m.NowH(), 0.0);
  m.Step(2);                // robot 1 -> B, arrives 0.1
  EXPECT_EQ(m.Robot(), 1);  // 0.1 < 0.5
  EXPECT_DOUBLE_EQ(m.NowH(), 0.1);
}

TEST(Rules, EqualArrivalsGoToTheLowestIndex) {
  Mission m = Fly(Make(2, 100, 10, {{3, 4, 10}, {4, 3, 10}, {8, 6, 10}}));
  m.Step(2);  // robot 0 -> (4, 3), distance 5
  m.Step(1);  // robot 1 -> (3, 4), distance 5
  ASSERT_EQ(m.robot(0).arrivalH, m.robot(1).arrivalH);
  EXPECT_EQ(m.Robot(), 0);
}

TEST(Rules, ChosenNodeIsAssignedAtOnce) {
  Mission m = Fly(Make(2, 100, 10, {{3, 4, 10}, {0, 1, 10}}));
  m.Step(1);
  EXPECT_FALSE(m.IsFeasible(1));
  EXPECT_EQ(m.taskState(1), TaskState::kAssigned);
  EXPECT_EQ(m.TaskOutcome(1), TaskState::kCompleted);  // known at the decision
  EXPECT_NE(m.WhyInfeasible(1).find("assigned"), std::string::npos);
}

TEST(Rules, DeadlineIsStrict) {
  // Distance 1 at 10 km/h: arrival 1/10 == 0.1 == the deadline: missed, no kit used.
  Mission m = Fly(Make(1, 100, 10, {{1, 0, 0.1}, {0, 2, 10}}));
  m.Step(1);
  EXPECT_EQ(m.robot(0).arrivalH, 0.1);
  EXPECT_EQ(m.TaskOutcome(1), TaskState::kMissed);
  EXPECT_EQ(m.robot(0).load, 10);
  EXPECT_EQ(m.Completed(), 0);
  // Just before the deadline: completed, one kit used.
  Mission ok = Fly(Make(1, 100, 10, {{1, 0, 0.10000001}, {0, 2, 10}}));
  ok.Step(1);
  EXPECT_EQ(ok.TaskOutcome(1), TaskState::kCompleted);
  EXPECT_EQ(ok.robot(0).load, 9);
  EXPECT_EQ(ok.Completed(), 1);
}

TEST(Rules, RangeCheckIncludesTheFlightHome) {
  // Range 2: T1 at 0.5 leaves 1.5. T2 at (0, 1): 0.5 there + 1.0 home = 1.5, feasible (>=).
  // T3 at (1, 0): from the depot 1 + 1 = 2, feasible; from T1 1.118 + 1 > 1.5, infeasible.
  Mission m = Fly(Make(1, 2.0, 10, {{0, 0.5, 10}, {0, 1.0, 10}, {1.0, 0.0, 10}, {0, 0.25, 10}}));
  EXPECT_TRUE(m.IsFeasible(3));
  m.Step(1);
  EXPECT_EQ(m.robot(0).rangeKm, 1.5);
  EXPECT_TRUE(m.IsFeasible(2));
  EXPECT_FALSE(m.IsFeasible(3));
  EXPECT_TRUE(m.IsFeasible(4));
  EXPECT_TRUE(m.IsFeasible(0));
  EXPECT_NE(m.WhyInfeasible(3).find("range"), std::string::npos);
}

TEST(Rules, RangeCheckFromTheDepot) {
  // T2 at (0.75, 1): round trip 2 * 1.25 = 2.5 > 2, never servable.
  Mission m = Fly(Make(1, 2.0, 10, {{0, 0.5, 10}, {0.75, 1.0, 10}}));
  EXPECT_FALSE(m.IsFeasible(2));
  EXPECT_EQ(m.TaskOutcome(2), TaskState::kMissed);
}

TEST(Rules, UnservableTaskIsMissedFromTheStartAndWarned) {
  const Scenario s = Make(1, 1.0, 10, {{0, 0.6, 10}});
  const std::vector<ScenarioIssue> issues = Validate(s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].severity, ScenarioIssue::Severity::kWarning);
  EXPECT_EQ(issues[0].field, "tasks[0]");
  Mission m = Fly(s);
  EXPECT_TRUE(m.Done());  // no active task at the first decision event
  EXPECT_EQ(m.Result().cost, 1.0);
}

TEST(Rules, PayloadIsRequired) {
  // Capacity 1: after one delivery only the depot is feasible; the depot refills.
  Mission m = Fly(Make(1, 100, 1, {{0, 1, 10}, {0, 2, 10}}));
  m.Step(1);
  EXPECT_EQ(m.robot(0).load, 0);
  EXPECT_FALSE(m.IsFeasible(2));
  EXPECT_NE(m.WhyInfeasible(2).find("payload"), std::string::npos);
  ASSERT_EQ(m.FeasibleNodes().size(), 1u);
  EXPECT_EQ(m.FeasibleNodes()[0], 0);
}

TEST(Rules, DepotRefillsRangeAndPayloadOnArrival) {
  Mission m = Fly(Make(2, 10, 1, {{0, 3, 10}, {0, 4, 10}, {3, 0, 10}}));
  m.Step(1);  // robot 0 -> (0, 3), arrives 0.3
  m.Step(3);  // robot 1 -> (3, 0), arrives 0.3
  EXPECT_EQ(m.Robot(), 0);
  m.Step(0);  // robot 0 home, arrives 0.6, range 10 - 6 = 4 until then
  EXPECT_EQ(m.robot(0).rangeKm, 4.0);
  EXPECT_EQ(m.robot(0).load, 0);
  EXPECT_EQ(m.Robot(), 1);  // robot 1 decides at 0.3: robot 0 not yet home
  m.Step(0);  // robot 1 home, arrives 0.6
  EXPECT_EQ(m.Robot(), 0);
  EXPECT_DOUBLE_EQ(m.NowH(), 0.6);
  EXPECT_EQ(m.robot(0).rangeKm, 10.0);
  EXPECT_EQ(m.robot(0).load, 1);
  EXPECT_TRUE(m.IsFeasible(2));
}

TEST(Rules, NoIdlingAtTheDepot) {
  Mission m = Fly(Make(1, 100, 10, {{0, 1, 10}, {0, 2, 10}}));
  EXPECT_FALSE(m.IsFeasible(0));  // at the depot with a feasible task
  EXPECT_NE(m.WhyInfeasible(0).find("idling"), std::string::npos);
  m.Step(1);
  EXPECT_TRUE(m.IsFeasible(0));   // away from the depot the depot is always feasible
  m.Step(0);
  EXPECT_FALSE(m.IsFeasible(0));
  EXPECT_THROW(m.Step(0), std::logic_error);
}

TEST(Rules, ExpiredTaskIsMissedAtItsDeadline) {
  // T1 3 km away (arrive 0.3); T2 expires at 0.2 unvisited; T3 keeps the mission on.
  Mission m = Fly(Make(1, 100, 10, {{0, 3, 10}, {5, 5, 0.2}, {0, 4, 10}}));
  m.Step(1);
  EXPECT_DOUBLE_EQ(m.NowH(), 0.3);
  EXPECT_FALSE(m.Done());
  EXPECT_FALSE(m.IsFeasible(2));
  EXPECT_EQ(m.taskState(2), TaskState::kMissed);
  EXPECT_EQ(m.TaskTimeH(2), 0.2);
  EXPECT_NE(m.WhyInfeasible(2).find("deadline"), std::string::npos);
  m.Step(3);
  EXPECT_TRUE(m.Done());
  EXPECT_EQ(m.Completed(), 2);
}

TEST(Rules, EndsAtTheFirstEventWithNoActiveTaskAndFliesHome) {
  // Robot 0 -> A (5 km), robot 1 -> B (1 km), robot 1 -> C (1 km): all assigned at t = 0.1,
  // the mission ends at robot 1's arrival at C (t = 0.2) with robot 0 still flying.
  const Scenario s = Make(2, 100, 10, {{3, 4, 10}, {0, 1, 10}, {0, 2, 10}});
  Mission m = Fly(s);
  m.Step(1);
  m.Step(2);
  EXPECT_FALSE(m.Done());
  m.Step(3);
  ASSERT_TRUE(m.Done());
  const Outcome o = m.Result();
  EXPECT_DOUBLE_EQ(o.endH, 0.2);
  EXPECT_EQ(o.completed, 3);
  EXPECT_EQ(o.decisions, 3);
  // Paper: 5 + 1 + 1 flown, then 5 (A) + 2 (C) home.
  EXPECT_DOUBLE_EQ(o.distanceKm, 14.0);
  const double dr = 14.0 / (std::sqrt(2.0) * 3);
  EXPECT_DOUBLE_EQ(o.cost, -std::exp(-dr * dr));
  EXPECT_DOUBLE_EQ(m.robot(0).distanceKm, 10.0);
  EXPECT_THROW(m.Step(0), std::logic_error);
}

TEST(Rules, CostWhenATaskIsMissedIsTheMissedFraction) {
  Mission m = Fly(Make(1, 100, 10, {{1, 0, 0.1}, {0, 2, 10}}));
  m.Step(1);  // missed (strict deadline)
  m.Step(2);
  ASSERT_TRUE(m.Done());
  EXPECT_EQ(m.Result().cost, 0.5);
  EXPECT_EQ(MissionCost(RuleSet::kPaper, 4, 3, 123.0), 0.25);
  EXPECT_EQ(MissionCost(RuleSet::kAuthorsCode, 4, 3, 123.0), 0.25);
}

TEST(Rules, CostWhenAllAreCompleted) {
  const double d = 3.0, n = 2;
  const double dr = d / (std::sqrt(2.0) * n);
  EXPECT_DOUBLE_EQ(MissionCost(RuleSet::kPaper, 2, 2, d), -std::exp(-dr * dr));
  EXPECT_DOUBLE_EQ(MissionCost(RuleSet::kAuthorsCode, 2, 2, d), -std::exp(-dr));
  EXPECT_LT(MissionCost(RuleSet::kPaper, 2, 2, d), 0.0);
}

TEST(AuthorsCodeRules, ExpiredTasksStayFeasibleAndAreMissedOnVisit) {
  Mission m = Fly(Make(1, 100, 10, {{0, 3, 10}, {0, 4, 0.2}}), RuleSet::kAuthorsCode);
  m.Step(1);
  EXPECT_DOUBLE_EQ(m.NowH(), 0.3);
  EXPECT_TRUE(m.IsFeasible(2));  // paper rules would have expired it
  m.Step(2);
  EXPECT_EQ(m.TaskOutcome(2), TaskState::kMissed);
  EXPECT_EQ(m.robot(0).load, 9);  // only the first kit used
  EXPECT_TRUE(m.Done());          // every task visited
  EXPECT_EQ(m.Result().cost, 0.5);
}

TEST(AuthorsCodeRules, MissionEndsOnlyWhenEveryTaskIsVisited) {
  const Scenario s = Make(1, 100, 10, {{0, 3, 10}, {0, 4, 0.2}});
  Mission paper = Fly(s, RuleSet::kPaper);
  paper.Step(1);
  EXPECT_TRUE(paper.Done());  // T2 expired: nothing active
  Mission code = Fly(s, RuleSet::kAuthorsCode);
  code.Step(1);
  EXPECT_FALSE(code.Done());
}

TEST(AuthorsCodeRules, NoFinalLegsAndExpOfDr) {
  const Scenario s = Make(2, 100, 10, {{3, 4, 10}, {0, 1, 10}, {0, 2, 10}});
  Mission m = Fly(s, RuleSet::kAuthorsCode);
  m.Step(1);
  m.Step(2);
  m.Step(3);
  ASSERT_TRUE(m.Done());
  EXPECT_DOUBLE_EQ(m.Result().distanceKm, 7.0);
  EXPECT_DOUBLE_EQ(m.Result().cost, -std::exp(-7.0 / (std::sqrt(2.0) * 3)));
}

TEST(Rules, CoLocatedTasksAndZeroLengthLegs) {
  // Two tasks at the same place, one at the depot's location: zero-length legs are legal
  // and every task is still served once.
  for (RuleSet rules : {RuleSet::kPaper, RuleSet::kAuthorsCode}) {
    Mission m = Fly(Make(2, 100, 10, {{0, 0, 10}, {1, 1, 10}, {1, 1, 10}}), rules);
    int steps = 0;
    while (!m.Done() && steps++ < 20) {
      const NodeSpan f = m.FeasibleNodes();
      m.Step(f[f.size() > 1 ? 1 : 0]);  // the first task when the depot is listed too
    }
    ASSERT_TRUE(m.Done());
    EXPECT_EQ(m.Completed(), 3);
  }
}

TEST(Mission, ProblemRejectsInvalidScenarios) {
  EXPECT_THROW(Problem(Make(0, 100, 10, {{0, 1, 10}}), RuleSet::kPaper), std::invalid_argument);
  EXPECT_THROW(Problem(Make(1, 100, 0, {{0, 1, 10}}), RuleSet::kPaper), std::invalid_argument);
  EXPECT_THROW(Problem(Make(1, 100, 10, {}), RuleSet::kPaper), std::invalid_argument);
}

TEST(Mission, InfeasibleStepThrowsAndChangesNothing) {
  Mission m = Fly(Make(1, 100, 10, {{0, 1, 10}, {0, 2, 10}}));
  EXPECT_THROW(m.Step(7), std::logic_error);
  EXPECT_THROW(m.Step(-1), std::logic_error);
  EXPECT_EQ(m.Decisions().size(), 0u);
  EXPECT_NE(m.WhyInfeasible(7).find("does not exist"), std::string::npos);
}

TEST(Mission, IsACopyableValue) {
  Mission a = Fly(Make(1, 100, 10, {{0, 1, 10}, {0, 2, 10}}));
  Mission b = a;
  a.Step(1);
  EXPECT_EQ(b.Decisions().size(), 0u);
  b.Step(2);
  EXPECT_EQ(a.Decisions()[0].node, 1);
  EXPECT_EQ(b.Decisions()[0].node, 2);
}

TEST(Mission, ResetRestartsTheSameMission) {
  Mission m = Fly(Make(2, 100, 10, {{3, 4, 10}, {0, 1, 10}, {0, 2, 10}}));
  m.Step(1);
  m.Step(2);
  m.Step(3);
  const Outcome first = m.Result();
  m.Reset();
  EXPECT_FALSE(m.Done());
  EXPECT_EQ(m.Decisions().size(), 0u);
  m.Step(1);
  m.Step(2);
  m.Step(3);
  EXPECT_EQ(m.Result().distanceKm, first.distanceKm);
}

std::vector<std::shared_ptr<const Problem>> PaperProblems(int count, int tasks, int robots, RuleSet rules) {
  GeneratorSpec spec;
  spec.count = count;
  spec.tasks = tasks;
  spec.fleet.robots = robots;
  std::vector<std::shared_ptr<const Problem>> out;
  for (Scenario& s : GeneratePaper(spec)) out.push_back(std::make_shared<const Problem>(s, rules));
  return out;
}

TEST(Batch, StepsLikeSingleMissionsWithoutAllocating) {
  for (RuleSet rules : {RuleSet::kPaper, RuleSet::kAuthorsCode}) {
    const auto problems = PaperProblems(8, 60, 5, rules);
    MissionBatch batch(problems);
    std::vector<Rng> rngs;
    for (int b = 0; b < batch.Size(); ++b) rngs.push_back(Rng::ForStream(3, b));
    std::vector<int> actions(batch.Size());
    const long before = g_allocations.load();
    while (!batch.AllDone()) {
      for (int b = 0; b < batch.Size(); ++b) {
        if (batch[b].Done()) continue;
        const NodeSpan f = batch[b].FeasibleNodes();
        actions[b] = f[rngs[b].Below(f.size())];
      }
      batch.Step(actions.data());
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << "stepping allocated";
    // The same missions one at a time, with the same streams.
    for (int b = 0; b < batch.Size(); ++b) {
      Mission m(problems[b]);
      Rng rng = Rng::ForStream(3, b);
      while (!m.Done()) {
        const NodeSpan f = m.FeasibleNodes();
        m.Step(f[rng.Below(f.size())]);
      }
      EXPECT_EQ(m.Result().distanceKm, batch[b].Result().distanceKm);
      EXPECT_EQ(m.Result().completed, batch[b].Result().completed);
    }
  }
}

TEST(Mission, MaskAgreesWithTheRulesOnRandomMissions) {
  // Brute-force restatement of "Feasible actions" checked at every decision.
  for (RuleSet rules : {RuleSet::kPaper, RuleSet::kAuthorsCode}) {
    for (const auto& problem : PaperProblems(6, 80, 4, rules)) {
      Mission m(problem);
      Rng rng(11);
      const Problem& p = *problem;
      while (!m.Done()) {
        const RobotState& rs = m.robot(m.Robot());
        bool anyTask = false;
        for (int k = 1; k <= p.NumTasks(); ++k) {
          const bool active = m.TaskRobot(k) < 0 && p.Servable(k) &&
                              (rules == RuleSet::kAuthorsCode || p.DeadlineH(k) > m.NowH());
          const bool feasible = active && rs.load >= 1 && rs.rangeKm >= p.Dist(rs.node, k) + p.HomeKm(k);
          ASSERT_EQ(m.IsFeasible(k), feasible) << "task " << k << " at t=" << m.NowH();
          anyTask |= feasible;
        }
        ASSERT_EQ(m.IsFeasible(0), !(rs.node == 0 && anyTask));
        // The feasible list is exactly {k : mask[k]}, ascending.
        const NodeSpan f = m.FeasibleNodes();
        std::vector<int> expected;
        for (int k = 0; k <= p.NumTasks(); ++k) {
          if (m.Mask()[k]) expected.push_back(k);
        }
        ASSERT_EQ(std::vector<int>(f.begin(), f.end()), expected);
        m.Step(f[rng.Below(f.size())]);
      }
    }
  }
}

}  // namespace
}  // namespace mrta::sim
