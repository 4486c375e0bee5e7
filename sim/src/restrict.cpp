// The known part of a mission (restrict.h): a scenario of the known tasks and past losses,
// and the real mission's decisions replayed on it.
#include "mrta/sim/restrict.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace mrta::sim {

namespace {

std::string Num(double v) { return std::to_string(v); }

/// The first field in which two robots differ ("" if none).
std::string CompareRobot(const Mission& a, const Mission& b, int r, const std::vector<int>& toOriginal) {
  const RobotState& x = a.robot(r);
  const RobotState& y = b.robot(r);
  const std::string who = "robot " + std::to_string(r) + ": ";
  if (toOriginal[x.node] != y.node) return who + "node " + std::to_string(toOriginal[x.node]) + " vs " + std::to_string(y.node);
  if (x.arrivalH != y.arrivalH) return who + "arrival " + Num(x.arrivalH) + " vs " + Num(y.arrivalH) + " h";
  if (x.rangeKm != y.rangeKm) return who + "range " + Num(x.rangeKm) + " vs " + Num(y.rangeKm) + " km";
  if (x.load != y.load) return who + "load " + std::to_string(x.load) + " vs " + std::to_string(y.load);
  if (x.distanceKm != y.distanceKm) return who + "distance " + Num(x.distanceKm) + " vs " + Num(y.distanceKm) + " km";
  if (x.tours != y.tours) return who + "tours " + std::to_string(x.tours) + " vs " + std::to_string(y.tours);
  if (x.delivered != y.delivered) return who + "delivered " + std::to_string(x.delivered) + " vs " + std::to_string(y.delivered);
  if (a.Lost(r) != b.Lost(r)) return who + "lost " + std::to_string(a.Lost(r)) + " vs " + std::to_string(b.Lost(r));
  if (a.Waiting(r) != b.Waiting(r)) return who + "waiting " + std::to_string(a.Waiting(r)) + " vs " + std::to_string(b.Waiting(r));
  return "";
}

/// The first field in which restricted task k and its real node differ ("" if none).
std::string CompareTask(const Mission& a, const Mission& b, int k, int real) {
  const std::string what = "task " + std::to_string(real) + ": ";
  if (!b.Known(real)) return what + "unknown in the real mission";
  if (a.taskState(k) != b.taskState(real)) return what + "state differs";
  if (a.TaskOutcome(k) != b.TaskOutcome(real)) return what + "outcome differs";
  if (a.TaskRobot(k) != b.TaskRobot(real)) return what + "robot " + std::to_string(a.TaskRobot(k)) + " vs " + std::to_string(b.TaskRobot(real));
  if (a.TaskTimeH(k) != b.TaskTimeH(real)) return what + "time " + Num(a.TaskTimeH(k)) + " vs " + Num(b.TaskTimeH(real)) + " h";
  return "";
}

}  // namespace

std::string CompareKnownState(const Mission& a, const Mission& b, const std::vector<int>& toOriginal) {
  if (static_cast<int>(toOriginal.size()) != a.problem().NumNodes()) return "the node map does not fit the problem";
  if (a.Done() != b.Done()) return std::string("done: ") + (a.Done() ? "yes" : "no") + " vs " + (b.Done() ? "yes" : "no");
  if (a.NowH() != b.NowH()) return "time " + Num(a.NowH()) + " vs " + Num(b.NowH()) + " h";
  if (!a.Done() && a.Robot() != b.Robot()) return "deciding robot " + std::to_string(a.Robot()) + " vs " + std::to_string(b.Robot());
  if (a.Decisions().size() != b.Decisions().size()) {
    return "decisions " + std::to_string(a.Decisions().size()) + " vs " + std::to_string(b.Decisions().size());
  }
  for (size_t i = 0; i < a.Decisions().size(); ++i) {
    const Decision& x = a.Decisions()[i];
    const Decision& y = b.Decisions()[i];
    if (x.robot != y.robot || toOriginal[x.node] != y.node || x.timeH != y.timeH || x.arrivalH != y.arrivalH) {
      return "decision " + std::to_string(i) + " differs";
    }
  }
  if (a.NumRobots() != b.NumRobots()) return "robots " + std::to_string(a.NumRobots()) + " vs " + std::to_string(b.NumRobots());
  for (int r = 0; r < a.NumRobots(); ++r) {
    const std::string diff = CompareRobot(a, b, r, toOriginal);
    if (!diff.empty()) return diff;
  }
  for (int k = 1; k < a.problem().NumNodes(); ++k) {
    const std::string diff = CompareTask(a, b, k, toOriginal[k]);
    if (!diff.empty()) return diff;
  }
  // The feasible nodes: the same nodes, so the same count (every feasible node is known).
  if (a.FeasibleNodes().size() != b.FeasibleNodes().size()) {
    return "feasible nodes " + std::to_string(a.FeasibleNodes().size()) + " vs " + std::to_string(b.FeasibleNodes().size());
  }
  for (int k : a.FeasibleNodes()) {
    if (!b.IsFeasible(toOriginal[k])) return "node " + std::to_string(toOriginal[k]) + " feasible in one only";
  }
  if (a.KnownVersion() != b.KnownVersion()) {
    return "known version " + std::to_string(a.KnownVersion()) + " vs " + std::to_string(b.KnownVersion());
  }
  if (a.Completed() != b.Completed()) return "completed " + std::to_string(a.Completed()) + " vs " + std::to_string(b.Completed());
  if (a.DistanceKm() != b.DistanceKm()) return "distance " + Num(a.DistanceKm()) + " vs " + Num(b.DistanceKm()) + " km";
  return "";
}

KnownMission RestrictToKnown(const Mission& real) {
  if (real.Done()) throw std::invalid_argument("RestrictToKnown: the mission is over");
  const Problem& p = real.problem();
  const Scenario& full = p.scenario();
  // Rules 12.8: the known tasks (renumbered in order), the robots lost so far.
  Scenario known = full;
  known.tasks.clear();
  known.losses.clear();
  std::vector<int> toOriginal{0};
  std::vector<int> toRestricted(static_cast<size_t>(p.NumNodes()), -1);
  toRestricted[0] = 0;
  for (int k = 1; k <= p.NumTasks(); ++k) {
    if (!real.Known(k)) continue;
    toRestricted[k] = static_cast<int>(toOriginal.size());
    toOriginal.push_back(k);
    known.tasks.push_back(full.tasks[k - 1]);
  }
  if (known.tasks.empty()) throw std::invalid_argument("RestrictToKnown: no task is known yet");
  for (const Loss& loss : full.losses) {
    if (real.Lost(loss.robot)) known.losses.push_back(loss);
  }
  // Open until now: the real mission went on at every decision event so far.
  auto problem = std::make_shared<const Problem>(std::move(known), p.rules(), OpenHorizon{real.NowH()});
  // The real decisions, mapped: every event before now happens at the same time here.
  Mission mission(problem);
  for (const Decision& d : real.Decisions()) {
    const int node = toRestricted[d.node];
    if (mission.Done() || mission.Robot() != d.robot || node < 0 || !mission.IsFeasible(node)) {
      const std::string why = mission.Done()                ? "the known mission is over"
                              : mission.Robot() != d.robot ? "robot " + std::to_string(mission.Robot()) + " decides"
                              : node < 0                   ? "the node is unknown"
                                                           : mission.WhyInfeasible(node);
      throw std::logic_error("RestrictToKnown: decision " + std::to_string(mission.Decisions().size()) + " (robot " +
                             std::to_string(d.robot) + " to node " + std::to_string(d.node) + " at " + Num(d.timeH) +
                             " h) does not replay on the known tasks: " + why);
    }
    mission.Step(node);
  }
  const std::string diff = CompareKnownState(mission, real, toOriginal);
  if (!diff.empty()) throw std::logic_error("RestrictToKnown: the known mission's state differs: " + diff);
  return KnownMission{std::move(problem), std::move(mission), std::move(toOriginal), std::move(toRestricted)};
}

}  // namespace mrta::sim
