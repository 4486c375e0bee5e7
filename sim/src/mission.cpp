// The rules of spec/mrta-rules.md. Each block cites the section it implements.
#include "mrta/sim/mission.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mrta::sim {

namespace {

// need[i] = d((cx, cy), (ax[i], ay[i])) + ah[i]: the range a robot at (cx, cy) needs to
// reach active task i and fly home. The hot loop of the simulator. sqrt and + are
// correctly rounded in every lane and FMA contraction is off, so the wider clones
// give bit-identical results.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__EMSCRIPTEN__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void NeedKm(const double* __restrict ax, const double* __restrict ay,
            const double* __restrict ah, double cx, double cy, size_t count,
            double* __restrict need) {
  for (size_t i = 0; i < count; ++i) {
    const double dx = ax[i] - cx, dy = ay[i] - cy;
    need[i] = std::sqrt(dx * dx + dy * dy) + ah[i];
  }
}

}  // namespace

Problem::Problem(Scenario scenario, RuleSet rules)
    : m_scenario(std::move(scenario)), m_rules(rules) {
  const int n = m_scenario.NumTasks();
  m_x.resize(n + 1);
  m_y.resize(n + 1);
  m_deadline.resize(n + 1);
  m_home.resize(n + 1);
  m_servable.resize(n + 1);
  m_x[0] = m_scenario.depotX;
  m_y[0] = m_scenario.depotY;
  m_deadline[0] = 0.0;
  for (int k = 1; k <= n; ++k) {
    const Task& t = m_scenario.tasks[k - 1];
    m_x[k] = t.x;
    m_y[k] = t.y;
    m_deadline[k] = t.deadlineH;
  }
  m_maxHome = 0.0;
  for (int k = 0; k <= n; ++k) {
    m_home[k] = Dist(k, 0);
    if (k > 0) m_maxHome = std::max(m_maxHome, m_home[k]);
    // Feasible actions: a task whose round trip from the depot exceeds the full range
    // can never be served. Same expression as the feasibility check from the depot.
    m_servable[k] = m_scenario.fleet.rangeKm >= m_home[k] + m_home[k];
  }
  // Bound on d(node, k) + d(k, depot) over all tasks k, for the simulator's shortcut:
  // the farthest task from each node plus the farthest task from the depot (triangle
  // bound d(node, depot) + max home instead of the O(N^2) scan for very large N). A
  // margin covers rounding, so range >= bound implies every exact check passes.
  m_reachAllKm.resize(n + 1);
  constexpr int kExactScanMaxTasks = 4096;
  for (int a = 0; a <= n; ++a) {
    double far = 0.0;
    if (n <= kExactScanMaxTasks) {
      for (int k = 1; k <= n; ++k) far = std::max(far, Dist(a, k));
    } else {
      far = m_home[a] + m_maxHome;
    }
    const double bound = far + m_maxHome;
    m_reachAllKm[a] = bound + 1e-9 * std::max(1.0, bound);
  }
}

double Problem::Dist(int a, int b) const {
  const double dx = m_x[a] - m_x[b];
  const double dy = m_y[a] - m_y[b];
  return std::sqrt(dx * dx + dy * dy);
}

double MissionCost(RuleSet rules, int tasks, int completed, double distanceKm) {
  // End of the mission and cost: J = r - u(-r) exp(-d_r^2); authors-code uses exp(-d_r).
  const double r = static_cast<double>(tasks - completed) / tasks;
  if (completed < tasks) return r;
  const double dr = distanceKm / (std::sqrt(2.0) * tasks);
  return rules == RuleSet::kPaper ? -std::exp(-dr * dr) : -std::exp(-dr);
}

Mission::Mission(std::shared_ptr<const Problem> problem) : m_problem(std::move(problem)) {
  if (!m_problem) throw std::invalid_argument("Mission: null problem");
  Reset();
}

void Mission::Reset() {
  const Problem& p = *m_problem;
  const int n = p.NumTasks();
  const Fleet& fleet = p.scenario().fleet;
  m_robots.assign(fleet.robots, RobotState{0, 0.0, fleet.rangeKm, fleet.capacity, 0.0, 0, 0});
  m_arrivalH.assign(fleet.robots, 0.0);
  m_homebound.clear();
  m_homebound.reserve(fleet.robots);
  m_taskState.assign(n + 1, TaskState::kUnvisited);
  m_taskRobot.assign(n + 1, -1);
  m_taskTimeH.assign(n + 1, 0.0);
  m_active.clear();
  m_activeX.clear();
  m_activeY.clear();
  m_activeHome.clear();
  m_active.reserve(n);
  m_activeX.reserve(n);
  m_activeY.reserve(n);
  m_activeHome.reserve(n);
  m_scratch.assign(n, 0.0);
  m_nextExpiryH = -std::numeric_limits<double>::infinity();  // prune at the first event
  for (int k = 1; k <= n; ++k) {
    if (p.Servable(k)) {
      m_active.push_back(k);
      m_activeX.push_back(p.X(k));
      m_activeY.push_back(p.Y(k));
      m_activeHome.push_back(p.HomeKm(k));
    } else {
      // Feasible actions: never servable, counts as missed from the start.
      m_taskState[k] = TaskState::kMissed;
    }
  }
  m_mask.assign(n + 1, 0);
  m_feasible.assign(n + 1, 0);
  m_feasibleFirst = m_feasibleEnd = 0;
  // Each depot decision but the robots' first is followed by a task decision (no idling
  // at the depot), so a mission has at most 2N + R decisions: no growth while stepping.
  m_decisions.clear();
  m_decisions.reserve(2 * static_cast<size_t>(n) + fleet.robots + 1);
  m_done = false;
  m_completed = 0;
  m_distanceKm = 0.0;
  m_nowH = 0.0;
  m_robot = 0;
  Advance();
}

void Mission::Advance() {
  const Problem& p = *m_problem;
  const Fleet& fleet = p.scenario().fleet;

  // Decision events: the robot with the earliest arrival decides; ties go to the lowest index.
  const double* arrival = m_arrivalH.data();
  const int robots = static_cast<int>(m_arrivalH.size());
  int next = 0;
  for (int r = 1; r < robots; ++r) {
    if (arrival[r] < arrival[next]) next = r;
  }
  m_robot = next;
  m_nowH = arrival[next];

  // Transition, depot: range and payload are reset on arrival, for every robot that has
  // arrived by now (so the other robots' states are current too).
  for (size_t i = 0; i < m_homebound.size();) {
    RobotState& rs = m_robots[m_homebound[i]];
    if (rs.arrivalH <= m_nowH) {
      rs.rangeKm = fleet.rangeKm;
      rs.load = fleet.capacity;
      m_homebound[i] = m_homebound.back();
      m_homebound.pop_back();
    } else {
      ++i;
    }
  }

  // Feasible actions: a task is active if unvisited and t_k > now (paper); under
  // authors-code an expired task stays feasible. Expired tasks leave the active list
  // here, missed at their deadline (checked only once `now` reaches the earliest
  // active deadline). The list stays in ascending node order.
  const bool paper = p.rules() == RuleSet::kPaper;
  if (paper && !(m_nextExpiryH > m_nowH)) PruneExpired();

  const RobotState& rs = m_robots[next];
  const int cur = rs.node;
  uint8_t* __restrict mask = m_mask.data();
  int* __restrict list = m_feasible.data();  // N + 1 slots: [0] the depot, then tasks
  for (size_t i = m_feasibleFirst; i < m_feasibleEnd; ++i) mask[list[i]] = 0;
  const size_t count = m_active.size();

  // End of the mission: the first decision event at which no task is active
  // (authors-code: every task visited, i.e. no unvisited task left).
  if (count == 0) {
    m_feasibleFirst = m_feasibleEnd = 0;
    Finish();
    return;
  }

  size_t n = 0;
  if (rs.load >= 1) {
    // range >= d(cur, k) + d(k, depot). Shortcut: with range for the farthest task from
    // here every active task is feasible, as for most decisions early in a tour.
    // Otherwise one vectorised pass over the packed coordinates, then a branch-free append.
    const double range = rs.rangeKm;
    const int* __restrict active = m_active.data();
    int* __restrict out = list + 1;
    if (range >= p.ReachAllKm(cur)) {
      for (size_t i = 0; i < count; ++i) {
        out[i] = active[i];
        mask[active[i]] = 1;
      }
      n = count;
    } else {
      double* __restrict need = m_scratch.data();
      NeedKm(m_activeX.data(), m_activeY.data(), m_activeHome.data(), p.X(cur), p.Y(cur), count, need);
      for (size_t i = 0; i < count; ++i) {
        const int k = active[i];
        const uint8_t ok = range >= need[i];
        out[n] = k;
        mask[k] = ok;
        n += ok;
      }
    }
  }

  // The depot is feasible unless the robot is at the depot and some task is feasible.
  list[0] = 0;
  m_feasibleEnd = n + 1;
  if (cur == 0 && n > 0) {
    m_feasibleFirst = 1;
  } else {
    m_feasibleFirst = 0;
    mask[0] = 1;
  }
}

void Mission::PruneExpired() {
  const Problem& p = *m_problem;
  size_t kept = 0;
  double nextExpiry = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < m_active.size(); ++i) {
    const int k = m_active[i];
    const double deadline = p.DeadlineH(k);
    if (!(deadline > m_nowH)) {
      m_taskState[k] = TaskState::kMissed;
      m_taskTimeH[k] = deadline;
      continue;
    }
    nextExpiry = std::min(nextExpiry, deadline);
    m_active[kept] = k;
    m_activeX[kept] = m_activeX[i];
    m_activeY[kept] = m_activeY[i];
    m_activeHome[kept] = m_activeHome[i];
    ++kept;
  }
  m_active.resize(kept);
  m_activeX.resize(kept);
  m_activeY.resize(kept);
  m_activeHome.resize(kept);
  m_nextExpiryH = nextExpiry;
}

void Mission::RemoveActive(int node) {
  auto it = std::lower_bound(m_active.begin(), m_active.end(), node);
  if (it == m_active.end() || *it != node) return;
  const std::ptrdiff_t i = it - m_active.begin();
  m_active.erase(it);
  m_activeX.erase(m_activeX.begin() + i);
  m_activeY.erase(m_activeY.begin() + i);
  m_activeHome.erase(m_activeHome.begin() + i);
}

void Mission::Finish() {
  const Problem& p = *m_problem;
  m_done = true;
  // End of the mission: every robot flies home; paper rules count these legs.
  if (p.rules() == RuleSet::kPaper) {
    for (RobotState& rs : m_robots) {
      const double leg = p.HomeKm(rs.node);
      rs.distanceKm += leg;
      m_distanceKm += leg;
    }
  }
}

void Mission::Step(int node) {
  if (m_done) throw std::logic_error("Mission::Step: the mission is over");
  if (!IsFeasible(node)) {
    throw std::logic_error("Mission::Step: node " + std::to_string(node) +
                           " is infeasible for robot " + std::to_string(m_robot) + " at t=" +
                           std::to_string(m_nowH) + " h");
  }
  const Problem& p = *m_problem;
  RobotState& rs = m_robots[m_robot];

  // Transition: leg, arrival = now + leg / speed, distance flown += leg, range -= leg.
  const double leg = p.Dist(rs.node, node);
  const double arrival = m_nowH + leg / p.scenario().fleet.speedKmh;
  rs.distanceKm += leg;
  m_distanceKm += leg;
  rs.rangeKm -= leg;
  if (node != 0) {
    if (rs.node == 0) ++rs.tours;
    // Completed iff arrival < t_k (strict); only then is a kit used. Known at the decision.
    m_taskRobot[node] = m_robot;
    m_taskTimeH[node] = arrival;
    if (arrival < p.DeadlineH(node)) {
      m_taskState[node] = TaskState::kCompleted;
      --rs.load;
      ++rs.delivered;
      ++m_completed;
    } else {
      m_taskState[node] = TaskState::kMissed;
    }
    // The chosen node is assigned at once: no other robot can choose it.
    RemoveActive(node);
  }
  m_decisions.push_back(Decision{m_robot, node, m_nowH, arrival});
  rs.node = node;
  rs.arrivalH = arrival;
  m_arrivalH[m_robot] = arrival;
  if (node == 0) m_homebound.push_back(m_robot);
  Advance();
}

std::string Mission::WhyInfeasible(int node) const {
  const Problem& p = *m_problem;
  if (m_done) return "the mission is over";
  if (node < 0 || node >= p.NumNodes()) {
    return "node " + std::to_string(node) + " does not exist (0 = depot, 1.." +
           std::to_string(p.NumTasks()) + " = tasks)";
  }
  if (m_mask[node]) return "";
  const RobotState& rs = m_robots[m_robot];
  if (node == 0) return "the robot is at the depot and a task is feasible (no idling)";
  if (!p.Servable(node)) return "its round trip from the depot exceeds the range";
  if (m_taskRobot[node] >= 0) {
    return "task already assigned to robot " + std::to_string(m_taskRobot[node]);
  }
  if (p.rules() == RuleSet::kPaper && !(p.DeadlineH(node) > m_nowH)) {
    return "its deadline has passed (t_k <= now)";
  }
  if (rs.load < 1) return "the robot has no payload left";
  const double need = p.Dist(rs.node, node) + p.HomeKm(node);
  return "range: needs " + std::to_string(need) + " km to reach it and fly home, has " +
         std::to_string(rs.rangeKm) + " km";
}

Outcome Mission::Result() const {
  Outcome o;
  o.tasks = m_problem->NumTasks();
  o.completed = m_completed;
  o.distanceKm = m_distanceKm;
  o.cost = MissionCost(m_problem->rules(), o.tasks, o.completed, o.distanceKm);
  o.decisions = static_cast<int>(m_decisions.size());
  o.endH = m_nowH;
  return o;
}

}  // namespace mrta::sim
