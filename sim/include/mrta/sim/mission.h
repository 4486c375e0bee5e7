// The MRTA simulator: the rules of docs/rules.md in one place.
//
// A Problem is the immutable, precomputed form of a Scenario under a rule set; a Mission
// is the state of one mission flown on it (a copyable value). The mission advances one
// decision event at a time: Robot() is the robot that decides now, Mask() says which
// nodes it may choose, Step(node) applies the choice and moves on to the next event.
// Steps allocate nothing: every buffer is sized at Reset().
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mrta/sim/scenario.h"

namespace mrta::sim {

/// The end of the known part of a mission at time T (sim::RestrictToKnown): the real
/// mission was not over at any decision event up to T (events unknown to the known part
/// kept it going), so the known part does not end at a decision event at or before
/// `untilH` either, and treats it as a dynamic mission. Negative: a whole scenario.
struct OpenHorizon {
  double untilH = -1.0;  ///< hours; < 0 for none
};

/// Scenario plus rule set plus precomputed geometry. Immutable; share it between
/// missions and threads through std::shared_ptr<const Problem>.
class Problem {
 public:
  /// Throws std::invalid_argument if Validate(scenario) reports an error.
  Problem(Scenario scenario, RuleSet rules) : Problem(std::move(scenario), rules, OpenHorizon{}) {}
  /// The known part of a mission (restrict.h); the same throws.
  Problem(Scenario scenario, RuleSet rules, OpenHorizon horizon);

  const Scenario& scenario() const { return m_scenario; }
  RuleSet rules() const { return m_rules; }
  int NumTasks() const { return m_scenario.NumTasks(); }
  int NumNodes() const { return NumTasks() + 1; }
  int NumRobots() const { return m_scenario.fleet.robots; }

  /// Node coordinates in km (node 0 = depot).
  double X(int node) const { return m_x[node]; }
  double Y(int node) const { return m_y[node]; }
  /// Deadline of task node k >= 1, in hours.
  double DeadlineH(int node) const { return m_deadline[node]; }
  /// Euclidean distance between two nodes in km.
  double Dist(int a, int b) const;
  /// Distance from node k to the depot, precomputed.
  double HomeKm(int node) const { return m_home[node]; }
  /// False for a task whose round trip from the depot exceeds the range: it can
  /// never be served and counts as missed from the start (rules: feasible actions).
  bool Servable(int node) const { return m_servable[node] != 0; }
  /// A range (km) from which a robot at `node` can reach any task and still fly home:
  /// an upper bound on d(node, k) + d(k, depot) over all tasks, with a rounding margin.
  double ReachAllKm(int node) const { return m_reachAllKm[node]; }
  /// Packed node arrays (index = node): x, y in km, distance to the depot in km.
  const double* Xs() const { return m_x.data(); }
  const double* Ys() const { return m_y.data(); }
  const double* HomesKm() const { return m_home.data(); }
  /// The servable tasks in order of deadline (ties by node index).
  const std::vector<int>& ByDeadline() const { return m_byDeadline; }

  /// Dynamic missions (docs/rules.md#dynamic): true if a task is released after the
  /// start or a robot is lost (or the problem is a known part, with an open horizon).
  bool Dynamic() const { return m_dynamic; }
  /// OpenHorizon::untilH (negative for a whole scenario).
  double OpenUntilH() const { return m_openUntilH; }
  /// Release time of task `node` in hours (0 for the depot and tasks known at the start).
  double ReleaseH(int node) const { return m_release[node]; }
  /// The tasks released after the start, by release time (ties by node index).
  const std::vector<int>& ByRelease() const { return m_byRelease; }
  /// The losses by time (ties by robot index).
  const std::vector<Loss>& LossesByTime() const { return m_losses; }
  /// When robot r is lost (+infinity if never).
  double LossH(int robot) const { return m_lossH.empty() ? kNever : m_lossH[robot]; }

  static constexpr double kNever = 1e300;  ///< "never" as a time, hours

 private:
  Scenario m_scenario;
  RuleSet m_rules;
  bool m_dynamic = false;
  double m_openUntilH = -1.0;
  std::vector<double> m_release, m_lossH;
  std::vector<int> m_byRelease;
  std::vector<Loss> m_losses;
  std::vector<double> m_x, m_y, m_deadline, m_home, m_reachAllKm;
  double m_maxHome = 0.0;
  std::vector<uint8_t> m_servable;
  std::vector<int> m_byDeadline;
};

/// State of one task. A visited task's outcome is known at the decision (rules:
/// transition); the timeline shows the change only at arrival.
enum class TaskState : uint8_t { kUnvisited, kAssigned, kCompleted, kMissed };

/// State of one robot at the current decision event.
struct RobotState {
  int node = 0;            ///< node it is flying to or standing at
  double arrivalH = 0.0;   ///< arrival time at `node`
  double rangeKm = 0.0;    ///< range left after reaching `node` (full again after a depot arrival)
  int load = 0;            ///< kits left after reaching `node`
  double distanceKm = 0.0; ///< distance flown so far (incl. the final leg home once done, paper rules)
  int tours = 0;           ///< tours started (departures from the depot to a task)
  int delivered = 0;       ///< kits delivered
};

/// A read-only view of node indices, valid until the mission's next Step() or Reset().
struct NodeSpan {
  const int* first = nullptr;
  size_t count = 0;
  const int* begin() const { return first; }
  const int* end() const { return first + count; }
  size_t size() const { return count; }
  bool empty() const { return count == 0; }
  int operator[](size_t i) const { return first[i]; }
};

/// One decision of a mission, in order.
struct Decision {
  int robot = 0;
  int node = 0;            ///< 0 = depot, 1..N = task
  double timeH = 0.0;      ///< mission time of the decision (the robot's departure)
  double arrivalH = 0.0;   ///< arrival at `node`
};

/// Outcome of a finished mission.
struct Outcome {
  int tasks = 0;
  int completed = 0;
  double distanceKm = 0.0;  ///< total of all robots, as the rule set counts it
  double cost = 0.0;        ///< J of docs/rules.md#cost
  int decisions = 0;
  double endH = 0.0;        ///< time of the final decision event
};

/// J from the outcome counts, following `rules`: r when a task is missed,
/// -exp(-d_r^2) (paper) or -exp(-d_r) (authors-code) when all are completed.
double MissionCost(RuleSet rules, int tasks, int completed, double distanceKm);

/// One mission being flown. Copyable value; holds a shared pointer to its Problem.
/// (A copy's buffers have no spare capacity: its first steps may allocate.)
class Mission {
 public:
  explicit Mission(std::shared_ptr<const Problem> problem);

  /// Back to t = 0: every robot at the depot, full range and payload.
  void Reset();

  const Problem& problem() const { return *m_problem; }
  const std::shared_ptr<const Problem>& problemPtr() const { return m_problem; }

  /// True once the end condition held at a decision event.
  bool Done() const { return m_done; }
  /// The robot deciding now (undefined when Done()).
  int Robot() const { return m_robot; }
  /// Mission time of the current decision event, hours.
  double NowH() const { return m_nowH; }

  /// Feasibility of every node 0..N for Robot(); 1 = feasible. All zero when Done().
  const uint8_t* Mask() const { return m_mask.data(); }
  bool IsFeasible(int node) const {
    return node >= 0 && node < problem().NumNodes() && m_mask[node] != 0;
  }
  /// Why `node` is infeasible for Robot() now, citing the rule ("" if it is feasible).
  std::string WhyInfeasible(int node) const;
  /// The feasible nodes in ascending order (depot first when feasible).
  NodeSpan FeasibleNodes() const {
    const int* base = m_feasibleInActive ? m_active.data() : m_feasible.data();
    return NodeSpan{base + m_feasibleFirst, m_feasibleEnd - m_feasibleFirst};
  }

  /// The depot, then the tasks still active, ascending: known and unvisited, and under
  /// paper rules not expired either (docs/rules.md). A task that leaves the list never
  /// becomes feasible again unless a dynamic event puts it back (a release, a lost
  /// robot's freed task); every feasible node is in it.
  NodeSpan ActiveNodes() const { return NodeSpan{m_active.data(), m_active.size()}; }

  /// Applies Robot()'s choice and advances to the next decision event (or the end).
  /// Throws std::logic_error if the mission is done or the node is infeasible.
  void Step(int node);

  const RobotState& robot(int r) const { return m_robots[r]; }
  int NumRobots() const { return static_cast<int>(m_robots.size()); }
  /// State of task `node` at NowH(): kAssigned while its robot is on the way.
  TaskState taskState(int node) const {
    const TaskState s = m_taskState[node];
    return (m_taskRobot[node] >= 0 && m_taskTimeH[node] > m_nowH) ? TaskState::kAssigned : s;
  }
  /// Final state of task `node` as far as known now: the outcome of a visit is known at
  /// the decision, so this is kCompleted/kMissed as soon as the task is chosen.
  TaskState TaskOutcome(int node) const { return m_taskState[node]; }
  /// Robot that visited task `node`, or -1.
  int TaskRobot(int node) const { return m_taskRobot[node]; }
  /// Arrival time at a visited task, the deadline of a task that expired unvisited, 0
  /// for a task no tour can reach (missed from the start, or from its release).
  double TaskTimeH(int node) const { return m_taskTimeH[node]; }

  /// Dynamic missions (docs/rules.md#dynamic). Whether task `node` is known at NowH()
  /// (released at or before it); every task of a static scenario is. A policy must not
  /// read an unknown task.
  bool Known(int node) const { return !m_dynamic || m_known[node] != 0; }
  /// Changes whenever a task is released (a network re-encodes the known tasks then).
  int KnownVersion() const { return m_knownVersion; }
  /// Whether robot r is lost by NowH(); a lost robot decides no more.
  bool Lost(int robot) const { return m_dynamic && m_lost[robot] != 0; }
  /// Whether robot r is waiting at the depot for the next availability event.
  bool Waiting(int robot) const { return m_dynamic && m_waiting[robot] != 0; }

  int Completed() const { return m_completed; }
  double DistanceKm() const { return m_distanceKm; }
  const std::vector<Decision>& Decisions() const { return m_decisions; }
  /// The outcome; meaningful once Done().
  Outcome Result() const;

 private:
  void Advance();
  void PruneExpired();
  void RemoveActive(int node);
  void InsertActive(int node);
  void Finish();
  // Dynamic missions: the next release or loss, applying those at a time (true if a task
  // became active), and whether a task may still become active.
  double NextEventH() const;
  bool ApplyEvents(double timeH);
  bool LoseRobot(const Loss& loss);
  bool ReleaseTask(int node);
  bool Pending() const;

  std::shared_ptr<const Problem> m_problem;
  std::vector<RobotState> m_robots;
  std::vector<double> m_arrivalH;  // m_robots[r].arrivalH, packed for the next-robot scan
  std::vector<int> m_homebound;    // robots flying to the depot, not yet refilled
  std::vector<TaskState> m_taskState;
  std::vector<int> m_taskRobot;
  std::vector<double> m_taskTimeH;
  // The depot, then the tasks still active (paper) / unvisited (authors-code) in ascending
  // order, with coordinates and distance home packed alongside for the feasibility loop.
  std::vector<int> m_active;
  std::vector<double> m_scratch;  // per active task: km needed to reach it and fly home
  size_t m_expiryCursor = 0;       // tasks of ByDeadline() before it have expired or been visited
  std::vector<uint8_t> m_mask;     // 0 for every task not active (cleared when it leaves)
  enum class MaskTasks : uint8_t { kNone, kAll, kMixed };
  MaskTasks m_maskTasks = MaskTasks::kNone;  // the active tasks' mask entries: all 0, all 1, mixed
  std::vector<int> m_feasible;     // N + 1 slots: the depot, then the feasible tasks
  bool m_feasibleInActive = false; // the feasible nodes are m_active[first, end), else m_feasible's
  size_t m_feasibleFirst = 0, m_feasibleEnd = 0;
  std::vector<Decision> m_decisions;
  int m_robot = 0;
  double m_nowH = 0.0;
  bool m_done = false;
  int m_completed = 0;
  double m_distanceKm = 0.0;
  // Dynamic missions only (empty otherwise).
  bool m_dynamic = false;
  std::vector<uint8_t> m_known, m_lost, m_waiting;
  std::vector<int> m_fromNode;     // per robot: where its current leg departed
  std::vector<double> m_departH;   // per robot: when
  size_t m_releaseCursor = 0, m_lossCursor = 0;
  int m_knownVersion = 0;
};

}  // namespace mrta::sim
