#include "mrta/sim/timeline.h"

#include <algorithm>

namespace mrta::sim {

Timeline::Timeline(const Mission& m)
    : m_problem(m.problemPtr()), m_legs(m.NumRobots()), m_decisions(m.Decisions()) {
  const Problem& p = *m_problem;
  const int n = p.NumTasks();
  m_taskRobot.assign(n + 1, -1);
  m_taskDecisionH.assign(n + 1, 0.0);
  m_taskArrivalH.assign(n + 1, 0.0);
  m_taskOutcome.assign(n + 1, TaskState::kUnvisited);
  m_cutVisits.assign(p.Dynamic() ? n + 1 : 0, {});
  m_lostAtH.assign(m.NumRobots(), Problem::kNever);
  // Losses up to now: the robot's leg in flight then ends there.
  for (int r = 0; r < m.NumRobots(); ++r) {
    if (m.Lost(r)) m_lostAtH[r] = p.LossH(r);
  }
  std::vector<int> at(m.NumRobots(), 0);
  for (size_t i = 0; i < m_decisions.size(); ++i) {
    const Decision& d = m_decisions[i];
    Leg leg{at[d.robot], d.node, d.timeH, d.arrivalH, static_cast<int>(i)};
    const double lostAt = m_lostAtH[d.robot];
    const bool cut = lostAt < Problem::kNever && d.arrivalH > lostAt;
    if (cut) leg.cutH = lostAt;
    m_legs[d.robot].push_back(leg);
    at[d.robot] = d.node;
    m_endH = std::max(m_endH, cut ? lostAt : d.arrivalH);
    if (d.node != 0 && cut) {
      m_cutVisits[d.node].push_back({d.timeH, lostAt});  // unvisited again at the loss
    } else if (d.node != 0) {
      m_taskRobot[d.node] = d.robot;
      m_taskDecisionH[d.node] = d.timeH;
      m_taskArrivalH[d.node] = d.arrivalH;
    }
  }
  for (int k = 1; k <= n; ++k) m_taskOutcome[k] = m.TaskOutcome(k);
  if (m.Done()) {
    // End of the mission: every robot not lost flies home from where its last leg ends.
    const double speed = p.scenario().fleet.speedKmh;
    for (int r = 0; r < m.NumRobots(); ++r) {
      const RobotState& rs = m.robot(r);
      if (rs.node == 0 || m.Lost(r)) continue;
      const double arrive = rs.arrivalH + p.HomeKm(rs.node) / speed;
      m_legs[r].push_back(Leg{rs.node, 0, rs.arrivalH, arrive, -1});
      m_endH = std::max(m_endH, arrive);
    }
  }
}

RobotPosition Timeline::PositionAt(int robot, double t) const {
  const Problem& p = *m_problem;
  const std::vector<Leg>& legs = m_legs[robot];
  RobotPosition pos{p.X(0), p.Y(0), -1, false};
  // Last leg departed at or before t.
  auto it = std::upper_bound(legs.begin(), legs.end(), t,
                             [](double tt, const Leg& l) { return tt < l.departH; });
  if (it == legs.begin()) return pos;
  const Leg& leg = *(it - 1);
  pos.leg = static_cast<int>(it - 1 - legs.begin());
  pos.lost = t >= m_lostAtH[robot];
  if (leg.cutH < Problem::kNever && t >= leg.cutH) t = leg.cutH;  // stays where it fell
  if (t >= leg.arriveH || leg.arriveH <= leg.departH) {
    pos.x = p.X(leg.to);
    pos.y = p.Y(leg.to);
    return pos;
  }
  const double u = (t - leg.departH) / (leg.arriveH - leg.departH);
  pos.x = p.X(leg.from) + u * (p.X(leg.to) - p.X(leg.from));
  pos.y = p.Y(leg.from) + u * (p.Y(leg.to) - p.Y(leg.from));
  pos.flying = !pos.lost;
  return pos;
}

TaskState Timeline::TaskStateAt(int node, double t) const {
  const Problem& p = *m_problem;
  if (!p.Servable(node)) return t >= p.ReleaseH(node) ? TaskState::kMissed : TaskState::kUnvisited;
  // A visit cut by its robot's loss: assigned from the decision to the loss.
  if (!m_cutVisits.empty()) {
    for (const auto& [decided, cut] : m_cutVisits[node]) {
      if (t >= decided && t < cut) return TaskState::kAssigned;
    }
  }
  if (m_taskRobot[node] >= 0) {
    if (t < m_taskDecisionH[node]) return TaskState::kUnvisited;
    if (t < m_taskArrivalH[node]) return TaskState::kAssigned;
    return m_taskOutcome[node];
  }
  if (m_taskOutcome[node] == TaskState::kMissed || p.rules() == RuleSet::kPaper) {
    return t >= p.DeadlineH(node) ? TaskState::kMissed : TaskState::kUnvisited;
  }
  return TaskState::kUnvisited;
}

int Timeline::DecisionsUpTo(double t) const {
  auto it = std::upper_bound(m_decisions.begin(), m_decisions.end(), t,
                             [](double tt, const Decision& d) { return tt < d.timeH; });
  return static_cast<int>(it - m_decisions.begin());
}

}  // namespace mrta::sim
