// The rules of docs/rules.md. Each block cites the section it implements.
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
void NeedKm(const int* __restrict nodes, const double* __restrict x, const double* __restrict y,
            const double* __restrict home, double cx, double cy, size_t count,
            double* __restrict need) {
  for (size_t i = 0; i < count; ++i) {
    const int k = nodes[i];
    const double dx = x[k] - cx, dy = y[k] - cy;
    need[i] = std::sqrt(dx * dx + dy * dy) + home[k];
  }
}

}  // namespace

Problem::Problem(Scenario scenario, RuleSet rules, OpenHorizon horizon)
    : m_scenario(std::move(scenario)), m_rules(rules), m_openUntilH(horizon.untilH < 0 ? -1.0 : horizon.untilH) {
  for (const ScenarioIssue& issue : Validate(m_scenario)) {
    if (issue.severity == ScenarioIssue::Severity::kError) {
      throw std::invalid_argument("invalid scenario: " + issue.field + ": " + issue.message);
    }
  }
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
    m_servable[k] = ServableFromDepot(m_scenario.fleet.rangeKm, m_home[k]);
  }
  for (int k = 1; k <= n; ++k) {
    if (m_servable[k]) m_byDeadline.push_back(k);
  }
  std::stable_sort(m_byDeadline.begin(), m_byDeadline.end(),
                   [&](int a, int b) { return m_deadline[a] < m_deadline[b]; });
  // Dynamic missions: releases after the start, losses, both in time order.
  m_dynamic = m_scenario.Dynamic() || m_openUntilH >= 0;
  m_release.assign(n + 1, 0.0);
  for (int k = 1; k <= n; ++k) {
    m_release[k] = m_scenario.tasks[k - 1].releaseH;
    if (m_release[k] > 0) m_byRelease.push_back(k);
  }
  std::stable_sort(m_byRelease.begin(), m_byRelease.end(),
                   [&](int a, int b) { return m_release[a] < m_release[b]; });
  m_losses = m_scenario.losses;
  std::stable_sort(m_losses.begin(), m_losses.end(), [](const Loss& a, const Loss& b) {
    return a.timeH < b.timeH || (a.timeH == b.timeH && a.robot < b.robot);
  });
  if (!m_losses.empty()) {
    m_lossH.assign(m_scenario.fleet.robots, kNever);
    for (const Loss& l : m_losses) m_lossH[l.robot] = l.timeH;
  }
  // Bound on d(node, k) + d(k, depot) over all tasks k, for the simulator's shortcut:
  // the farthest corner of the tasks' bounding box from the node (no task is farther)
  // plus the farthest task from the depot. O(N); a margin covers rounding, so
  // range >= bound implies every exact check passes.
  double minX = m_x[0], maxX = m_x[0], minY = m_y[0], maxY = m_y[0];
  for (int k = 1; k <= n; ++k) {
    minX = std::min(minX, m_x[k]), maxX = std::max(maxX, m_x[k]);
    minY = std::min(minY, m_y[k]), maxY = std::max(maxY, m_y[k]);
  }
  m_reachAllKm.resize(n + 1);
  for (int a = 0; a <= n; ++a) {
    const double dx = std::max(m_x[a] - minX, maxX - m_x[a]);
    const double dy = std::max(m_y[a] - minY, maxY - m_y[a]);
    const double bound = std::sqrt(dx * dx + dy * dy) + m_maxHome;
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
  // The active list starts with the depot (node 0) as a sentinel, so that a span of it
  // is the feasible list when every active task is feasible and the depot is too.
  m_active.assign(1, 0);
  m_active.reserve(n + 1);
  m_scratch.assign(n + 1, 0.0);
  m_expiryCursor = 0;
  // Dynamic missions: a task released later is unknown until then (not active, and not
  // missed yet even if no tour can reach it: a policy may not learn of it before).
  m_dynamic = p.Dynamic();
  m_known.assign(m_dynamic ? n + 1 : 0, 1);
  m_lost.assign(m_dynamic ? fleet.robots : 0, 0);
  m_waiting.assign(m_dynamic ? fleet.robots : 0, 0);
  m_fromNode.assign(m_dynamic ? fleet.robots : 0, 0);
  m_departH.assign(m_dynamic ? fleet.robots : 0, 0.0);
  m_releaseCursor = m_lossCursor = 0;
  m_knownVersion = 0;
  for (int k = 1; k <= n; ++k) {
    if (m_dynamic && p.ReleaseH(k) > 0) {
      m_known[k] = 0;
    } else if (p.Servable(k)) {
      m_active.push_back(k);
    } else {
      // Feasible actions: never servable, counts as missed from the start.
      m_taskState[k] = TaskState::kMissed;
    }
  }
  m_mask.assign(n + 1, 0);
  m_maskTasks = MaskTasks::kNone;
  m_feasible.assign(n + 1, 0);
  m_feasibleInActive = false;
  m_feasibleFirst = m_feasibleEnd = 0;
  // Each depot decision but the robots' first is followed by a task decision (no idling
  // at the depot), so a mission has at most 2N + R decisions: no growth while stepping.
  // (A dynamic mission's waits and freed tasks add decisions; it may grow.)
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
  double earliest = arrival[0];
  for (;;) {
    // Branch-free scan (the comparisons are unpredictable): strict < keeps the lowest index.
    next = 0;
    earliest = arrival[0];
    for (int r = 1; r < robots; ++r) {
      const bool earlier = arrival[r] < earliest;
      earliest = earlier ? arrival[r] : earliest;
      next = earlier ? r : next;
    }
    if (!m_dynamic) break;
    // Dynamic missions: releases and losses at or before the next decision apply first
    // (lost and waiting robots have no arrival; an availability event wakes the waiting).
    const double event = NextEventH();
    if (event < Problem::kNever && event <= earliest) {
      ApplyEvents(event);
      continue;
    }
    if (!(earliest < Problem::kNever)) {
      // Nobody will decide again (every robot lost, or waiting with nothing to come).
      m_mask[0] = 0;
      m_feasibleInActive = false;
      m_feasibleFirst = m_feasibleEnd = 0;
      Finish();
      return;
    }
    break;
  }
  m_robot = next;
  m_nowH = earliest;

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
  if (paper) PruneExpired();

  const RobotState& rs = m_robots[next];
  const int cur = rs.node;
  // Invariant: mask[k] == 0 for every task not in the active list (cleared when it
  // leaves), so only the active tasks and the depot are written here.
  uint8_t* __restrict mask = m_mask.data();
  const int* __restrict active = m_active.data();  // [0] is the depot sentinel
  const size_t count = m_active.size() - 1;

  // End of the mission: the first decision event at which no task is active
  // (authors-code: every task visited, i.e. no unvisited task left) and, in a dynamic
  // mission, none may become active later.
  if (count == 0 && (!m_dynamic || !Pending())) {
    mask[0] = 0;
    m_feasibleInActive = false;
    m_feasibleFirst = m_feasibleEnd = 0;
    Finish();
    return;
  }

  size_t n = 0;
  const double range = rs.rangeKm;
  // m_maskTasks remembers when the task part of the mask is uniform, so that a run of
  // such decisions rewrites nothing.
  if (rs.load < 1) {
    if (m_maskTasks != MaskTasks::kNone) {
      for (size_t i = 1; i <= count; ++i) mask[active[i]] = 0;
      m_maskTasks = MaskTasks::kNone;
    }
    m_feasibleInActive = false;
  } else if (range >= p.ReachAllKm(cur)) {
    // range >= d(cur, k) + d(k, depot) holds for every task: with range for the farthest
    // task from here, as for most decisions early in a tour. The active list is the list.
    if (m_maskTasks != MaskTasks::kAll) {
      for (size_t i = 1; i <= count; ++i) mask[active[i]] = 1;
      m_maskTasks = MaskTasks::kAll;
    }
    n = count;
    m_feasibleInActive = true;
  } else {
    m_maskTasks = MaskTasks::kMixed;
    // One vectorised pass over the packed coordinates, then a branch-free append.
    double* __restrict need = m_scratch.data();
    NeedKm(active + 1, p.Xs(), p.Ys(), p.HomesKm(), p.X(cur), p.Y(cur), count, need);
    int* __restrict out = m_feasible.data() + 1;  // [0] is always the depot
    for (size_t i = 0; i < count; ++i) {
      const int k = active[i + 1];
      const uint8_t ok = range >= need[i];
      out[n] = k;
      mask[k] = ok;
      n += ok;
    }
    m_feasibleInActive = false;
  }

  // The depot is feasible unless the robot is at the depot and some task is feasible.
  m_feasibleEnd = n + 1;
  const bool depot = !(cur == 0 && n > 0);
  m_feasibleFirst = depot ? 0 : 1;
  mask[0] = depot;
}

void Mission::PruneExpired() {
  // Walks the tasks in deadline order up to now; those still active expire (missed).
  const Problem& p = *m_problem;
  const std::vector<int>& order = p.ByDeadline();
  while (m_expiryCursor < order.size() && !(p.DeadlineH(order[m_expiryCursor]) > m_nowH)) {
    const int k = order[m_expiryCursor++];
    if (m_taskRobot[k] >= 0) continue;  // visited before its deadline
    m_taskState[k] = TaskState::kMissed;
    m_taskTimeH[k] = p.DeadlineH(k);
    RemoveActive(k);
  }
}

void Mission::RemoveActive(int node) {
  auto it = std::lower_bound(m_active.begin() + 1, m_active.end(), node);
  if (it == m_active.end() || *it != node) return;
  m_active.erase(it);
  m_mask[node] = 0;
}

void Mission::Finish() {
  const Problem& p = *m_problem;
  m_done = true;
  // End of the mission: every robot not lost flies home; paper rules count these legs.
  if (p.rules() == RuleSet::kPaper) {
    for (size_t r = 0; r < m_robots.size(); ++r) {
      if (Lost(static_cast<int>(r))) continue;
      RobotState& rs = m_robots[r];
      const double leg = p.HomeKm(rs.node);
      rs.distanceKm += leg;
      m_distanceKm += leg;
    }
  }
}

void Mission::InsertActive(int node) {
  auto it = std::lower_bound(m_active.begin() + 1, m_active.end(), node);
  if (it != m_active.end() && *it == node) return;
  m_active.insert(it, node);
  m_mask[node] = 0;
  // The mask's task part is no longer uniform: the next decision writes it again.
  if (m_maskTasks == MaskTasks::kAll) m_maskTasks = MaskTasks::kMixed;
}

// Dynamic missions (docs/rules.md#dynamic).

double Mission::NextEventH() const {
  const Problem& p = *m_problem;
  double t = Problem::kNever;
  if (m_releaseCursor < p.ByRelease().size()) t = p.ReleaseH(p.ByRelease()[m_releaseCursor]);
  if (m_lossCursor < p.LossesByTime().size()) t = std::min(t, p.LossesByTime()[m_lossCursor].timeH);
  return t;
}

bool Mission::ApplyEvents(double timeH) {
  // Losses, then releases, at this time; an availability event (a task becomes active)
  // wakes every waiting robot, which then decides at this time.
  const Problem& p = *m_problem;
  bool available = false;
  while (m_lossCursor < p.LossesByTime().size() && p.LossesByTime()[m_lossCursor].timeH <= timeH) {
    available = LoseRobot(p.LossesByTime()[m_lossCursor++]) || available;
  }
  while (m_releaseCursor < p.ByRelease().size() && p.ReleaseH(p.ByRelease()[m_releaseCursor]) <= timeH) {
    available = ReleaseTask(p.ByRelease()[m_releaseCursor++]) || available;
  }
  if (available) {
    for (size_t r = 0; r < m_robots.size(); ++r) {
      if (!m_waiting[r]) continue;
      m_waiting[r] = 0;
      m_robots[r].arrivalH = timeH;
      m_arrivalH[r] = timeH;
    }
  }
  return available;
}

bool Mission::LoseRobot(const Loss& loss) {
  // Losses: the robot decides no more and flies no final leg home. A leg in flight past
  // the loss is cut there: the distance counts up to the loss, and a task it was flying
  // to is unvisited again (active if its deadline is still ahead; missed otherwise).
  const Problem& p = *m_problem;
  const int r = loss.robot;
  const double tau = loss.timeH;
  RobotState& rs = m_robots[r];
  m_lost[r] = 1;
  m_waiting[r] = 0;
  m_arrivalH[r] = Problem::kNever;
  bool available = false;
  if (rs.arrivalH > tau) {
    const double leg = p.Dist(m_fromNode[r], rs.node);
    const double flown = std::min(leg, p.scenario().fleet.speedKmh * std::max(0.0, tau - m_departH[r]));
    rs.distanceKm -= leg - flown;
    m_distanceKm -= leg - flown;
    const int k = rs.node;
    if (k != 0) {
      if (m_taskState[k] == TaskState::kCompleted) {
        --m_completed;
        --rs.delivered;
      }
      m_taskRobot[k] = -1;
      m_taskTimeH[k] = 0.0;
      m_taskState[k] = TaskState::kUnvisited;
      if (p.rules() == RuleSet::kAuthorsCode || p.DeadlineH(k) > tau) {
        InsertActive(k);
        available = true;
      } else {
        m_taskState[k] = TaskState::kMissed;
        m_taskTimeH[k] = p.DeadlineH(k);
      }
    }
    rs.arrivalH = tau;
  }
  const auto home = std::find(m_homebound.begin(), m_homebound.end(), r);
  if (home != m_homebound.end()) {
    *home = m_homebound.back();
    m_homebound.pop_back();
  }
  return available;
}

bool Mission::ReleaseTask(int node) {
  // Releases: known from now on; active, unless no tour can ever reach it (missed).
  m_known[node] = 1;
  ++m_knownVersion;
  if (!m_problem->Servable(node)) {
    m_taskState[node] = TaskState::kMissed;
    return false;
  }
  InsertActive(node);
  return true;
}

bool Mission::Pending() const {
  // End, dynamic: a release to come, or a robot to be lost later flying to a task that it
  // would reach after its loss, whose deadline is still ahead then (it could become active).
  const Problem& p = *m_problem;
  if (m_releaseCursor < p.ByRelease().size()) return true;
  // The known part of a mission: the real one went on up to its horizon (restrict.h).
  if (m_nowH <= p.OpenUntilH()) return true;
  for (size_t r = 0; r < m_robots.size(); ++r) {
    if (m_lost[r]) continue;
    const double tau = p.LossH(static_cast<int>(r));
    const RobotState& rs = m_robots[r];
    if (tau < Problem::kNever && rs.node != 0 && rs.arrivalH > tau &&
        (p.rules() == RuleSet::kAuthorsCode || p.DeadlineH(rs.node) > tau)) {
      return true;
    }
  }
  return false;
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
  // Waiting (dynamic): the depot chosen at the depot, which the rules allow only when no
  // task is feasible there; the robot decides again at the next availability event.
  const bool wait = m_dynamic && node == 0 && rs.node == 0;
  if (m_dynamic) {
    m_fromNode[m_robot] = rs.node;
    m_departH[m_robot] = m_nowH;
  }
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
  Decision& d = m_decisions.emplace_back();  // fields written in place (no temporary)
  d.robot = m_robot;
  d.node = node;
  d.timeH = m_nowH;
  d.arrivalH = arrival;
  rs.node = node;
  rs.arrivalH = arrival;
  m_arrivalH[m_robot] = arrival;
  if (wait) {
    m_waiting[m_robot] = 1;
    m_arrivalH[m_robot] = Problem::kNever;
  } else if (node == 0) {
    m_homebound.push_back(m_robot);
  }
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
  if (!Known(node)) return "the task is not known yet (released at " + std::to_string(p.ReleaseH(node)) + " h)";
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
