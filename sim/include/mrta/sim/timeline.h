// A mission as a function of time, for playback: every leg of every robot (including
// the final flights home), each robot's position and each task's state at any time t.
#pragma once

#include <vector>

#include "mrta/sim/mission.h"

namespace mrta::sim {

/// One flight of one robot between two nodes.
struct Leg {
  int from = 0;
  int to = 0;
  double departH = 0.0;
  double arriveH = 0.0;
  int decision = -1;  ///< index into the mission's decisions; -1 for the final flight home
  /// Dynamic missions: the robot was lost during this leg, which ends there (hours;
  /// Problem::kNever for a leg flown to its end).
  double cutH = Problem::kNever;
};

/// Where a robot is at some time.
struct RobotPosition {
  double x = 0.0, y = 0.0;  ///< km
  int leg = -1;             ///< index into Legs(robot) of the leg flown or last flown; -1 before any
  bool flying = false;      ///< strictly between departure and arrival of a leg
  bool lost = false;        ///< the robot is lost by then (it stays where it fell)
};

class Timeline {
 public:
  /// Builds the timeline of a mission flown so far (finished or not). For a finished
  /// mission the final flights home are added as legs.
  explicit Timeline(const Mission& mission);

  const Problem& problem() const { return *m_problem; }
  int NumRobots() const { return static_cast<int>(m_legs.size()); }
  const std::vector<Leg>& Legs(int robot) const { return m_legs[robot]; }
  /// Time the last robot lands (finished missions), else the last known arrival.
  double EndH() const { return m_endH; }
  const std::vector<Decision>& Decisions() const { return m_decisions; }

  /// Position of `robot` at time t (linear along its leg).
  RobotPosition PositionAt(int robot, double tH) const;
  /// State of task `node` at time t: unvisited, assigned between the decision and the
  /// arrival, then completed or missed; a task that expires unvisited is missed from its
  /// deadline, a task no tour can reach is missed from the start.
  TaskState TaskStateAt(int node, double tH) const;
  /// Number of decisions taken at or before t.
  int DecisionsUpTo(double tH) const;
  /// Dynamic missions: whether a task is known at t (released at or before it), and when
  /// robot r is lost (Problem::kNever if it is not).
  bool KnownAt(int node, double tH) const { return tH >= m_problem->ReleaseH(node); }
  double LostAtH(int robot) const { return m_lostAtH[robot]; }
  /// Robot that visited a task (-1 if none), and its arrival time there.
  int TaskRobot(int node) const { return m_taskRobot[node]; }
  double TaskArrivalH(int node) const { return m_taskArrivalH[node]; }

 private:
  std::shared_ptr<const Problem> m_problem;
  std::vector<std::vector<Leg>> m_legs;
  std::vector<Decision> m_decisions;
  std::vector<int> m_taskRobot;
  std::vector<double> m_taskDecisionH, m_taskArrivalH;
  // Visits cut by a loss: per task, the (decision, cut) times of each such visit.
  std::vector<std::vector<std::pair<double, double>>> m_cutVisits;
  std::vector<double> m_lostAtH;
  std::vector<TaskState> m_taskOutcome;
  double m_endH = 0.0;
};

}  // namespace mrta::sim
