// Scenario: the description of one MRTA mission (area, depot, fleet, tasks, and for a
// dynamic mission the tasks' release times and the robots' losses, docs/rules.md#dynamic).
// Units: kilometres, hours, km/h, kits. Plain values, no I/O (see mrta/io/scenario_io.h).
#pragma once

#include <string>
#include <vector>

namespace mrta::sim {

/// One victim to serve: location in km, deadline in hours from mission start, and the
/// time it is reported (released): unknown to every policy before it (0: known at the start).
struct Task {
  double x = 0.0;
  double y = 0.0;
  double deadlineH = 0.0;
  double releaseH = 0.0;  ///< 0 <= releaseH < deadlineH
};

/// A robot lost for good at a time (docs/rules.md#dynamic): no further decision, its leg
/// in flight cut there.
struct Loss {
  int robot = 0;
  double timeH = 0.0;  ///< >= 0; 0 removes the robot before the first decision
};

/// The homogeneous UAV fleet. Every robot starts at the depot at t = 0.
struct Fleet {
  int robots = 20;          ///< number of UAVs, >= 1
  double rangeKm = 4.0;     ///< ferry range per tour (refilled at the depot)
  int capacity = 10;        ///< survival kits per tour (refilled at the depot)
  double speedKmh = 10.0;   ///< cruise speed
};

/// A whole scenario. Node numbering everywhere: 0 = depot, 1..N = tasks in this order.
struct Scenario {
  std::string name;              ///< optional label ("" when absent)
  double widthKm = 1.0;          ///< area is [0, widthKm] x [0, heightKm]
  double heightKm = 1.0;
  double depotX = 0.5;
  double depotY = 0.5;
  Fleet fleet;
  std::vector<Task> tasks;
  std::vector<Loss> losses;      ///< at most one per robot, any order

  int NumTasks() const { return static_cast<int>(tasks.size()); }
  /// True if some task is released after the start or some robot is lost.
  bool Dynamic() const;
};

/// Which rule set of docs/rules.md#rule-sets the simulator applies.
enum class RuleSet {
  kPaper,        ///< the paper's text (default)
  kAuthorsCode,  ///< the authors' public code: expired tasks stay feasible, no final legs, exp(-d)
};

/// "paper" / "authors-code".
const char* RuleSetName(RuleSet rules);
/// Parses "paper" / "authors-code"; returns false on anything else.
bool ParseRuleSet(const std::string& text, RuleSet* out);

/// Largest fleet a scenario may have (a sanity bound: memory grows with the fleet).
constexpr int kMaxRobots = 100000;
/// Largest number of tasks (a sanity bound: a step costs O(N), a mission O(N^2)).
constexpr int kMaxTasks = 100000;

/// One problem found by Validate(). `field` is a JSON-style path such as "tasks[3].deadline".
struct ScenarioIssue {
  enum class Severity { kError, kWarning };
  Severity severity = Severity::kError;
  std::string field;
  std::string message;
};

/// Checks the semantic constraints of a scenario (finite numbers, positive fleet
/// parameters, at most kMaxRobots robots, at least one task, positive deadlines, releases
/// in [0, deadline), losses of existing robots at times >= 0, at most one per robot,
/// everything inside the area) and
/// warns about tasks whose round trip from the depot exceeds the range (they can never
/// be served and count as missed from the start). Errors first, then warnings.
std::vector<ScenarioIssue> Validate(const Scenario& scenario);

/// Rules, feasible actions: can a robot with full range fly from the depot to the task
/// at `homeKm` from it and back? The one expression used by Validate and the simulator.
inline bool ServableFromDepot(double rangeKm, double homeKm) { return rangeKm >= homeKm + homeKm; }

/// True if `issues` holds at least one error.
bool HasErrors(const std::vector<ScenarioIssue>& issues);

}  // namespace mrta::sim
