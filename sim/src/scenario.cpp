#include "mrta/sim/scenario.h"

#include <cmath>
#include <string>

namespace mrta::sim {

const char* RuleSetName(RuleSet rules) {
  return rules == RuleSet::kPaper ? "paper" : "authors-code";
}

bool ParseRuleSet(const std::string& text, RuleSet* out) {
  if (text == "paper") {
    *out = RuleSet::kPaper;
    return true;
  }
  if (text == "authors-code") {
    *out = RuleSet::kAuthorsCode;
    return true;
  }
  return false;
}

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

std::vector<ScenarioIssue> Validate(const Scenario& s) {
  std::vector<ScenarioIssue> errors;
  std::vector<ScenarioIssue> warnings;
  auto error = [&](std::string field, std::string message) {
    errors.push_back({ScenarioIssue::Severity::kError, std::move(field), std::move(message)});
  };
  auto finitePositive = [&](const char* field, double v) {
    if (!std::isfinite(v)) {
      error(field, "must be a finite number, got " + Num(v));
      return false;
    }
    if (!(v > 0)) {
      error(field, "must be > 0, got " + Num(v));
      return false;
    }
    return true;
  };

  const bool areaOk = finitePositive("area[0]", s.widthKm) & finitePositive("area[1]", s.heightKm);
  auto inside = [&](const std::string& field, double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) {
      error(field, "coordinates must be finite numbers, got (" + Num(x) + ", " + Num(y) + ")");
      return false;
    }
    if (areaOk && (x < 0 || y < 0 || x > s.widthKm || y > s.heightKm)) {
      error(field, "(" + Num(x) + ", " + Num(y) + ") lies outside the area [0, " +
                       Num(s.widthKm) + "] x [0, " + Num(s.heightKm) + "]");
      return false;
    }
    return true;
  };
  const bool depotOk = inside("depot", s.depotX, s.depotY);

  if (s.fleet.robots < 1) error("fleet.robots", "must be >= 1, got " + std::to_string(s.fleet.robots));
  if (s.fleet.robots > kMaxRobots) {
    error("fleet.robots", "must be <= " + std::to_string(kMaxRobots) + ", got " + std::to_string(s.fleet.robots));
  }
  const bool rangeOk = finitePositive("fleet.range", s.fleet.rangeKm);
  if (s.fleet.capacity < 1) {
    error("fleet.capacity", "must be >= 1, got " + std::to_string(s.fleet.capacity));
  }
  finitePositive("fleet.speed", s.fleet.speedKmh);

  if (s.tasks.empty()) error("tasks", "a scenario needs at least one task");
  if (s.tasks.size() > static_cast<size_t>(kMaxTasks)) {
    error("tasks", "at most " + std::to_string(kMaxTasks) + " tasks, got " + std::to_string(s.tasks.size()));
  }
  for (size_t i = 0; i < s.tasks.size(); ++i) {
    const Task& t = s.tasks[i];
    const std::string at = "tasks[" + std::to_string(i) + "]";
    const bool posOk = inside(at, t.x, t.y);
    if (!std::isfinite(t.deadlineH)) {
      error(at + ".deadline", "must be a finite number, got " + Num(t.deadlineH));
    } else if (!(t.deadlineH > 0)) {
      error(at + ".deadline", "must be > 0 hours, got " + Num(t.deadlineH));
    }
    if (!std::isfinite(t.releaseH)) {
      error(at + ".release", "must be a finite number, got " + Num(t.releaseH));
    } else if (t.releaseH < 0) {
      error(at + ".release", "must be >= 0 hours, got " + Num(t.releaseH));
    } else if (std::isfinite(t.deadlineH) && !(t.releaseH < t.deadlineH)) {
      error(at + ".release", "must be before the deadline (" + Num(t.deadlineH) + " h), got " + Num(t.releaseH));
    }
    if (posOk && depotOk && rangeOk) {
      const double dx = t.x - s.depotX, dy = t.y - s.depotY;
      const double home = std::sqrt(dx * dx + dy * dy);
      if (!ServableFromDepot(s.fleet.rangeKm, home)) {
        warnings.push_back({ScenarioIssue::Severity::kWarning, at,
                            "round trip from the depot (" + Num(2 * home) +
                                " km) exceeds the range (" + Num(s.fleet.rangeKm) +
                                " km): the task counts as missed"});
      }
    }
  }
  std::vector<int> lostAt(s.fleet.robots > 0 && s.fleet.robots <= kMaxRobots ? s.fleet.robots : 0, -1);
  for (size_t j = 0; j < s.losses.size(); ++j) {
    const Loss& l = s.losses[j];
    const std::string at = "losses[" + std::to_string(j) + "]";
    if (l.robot < 0 || l.robot >= s.fleet.robots) {
      error(at + ".robot", "robot " + std::to_string(l.robot) + " does not exist (the fleet has robots 0.." +
                               std::to_string(s.fleet.robots - 1) + ")");
    } else if (static_cast<size_t>(l.robot) < lostAt.size()) {
      if (lostAt[l.robot] >= 0) {
        error(at + ".robot", "robot " + std::to_string(l.robot) + " is already lost in losses[" +
                                 std::to_string(lostAt[l.robot]) + "]");
      }
      lostAt[l.robot] = static_cast<int>(j);
    }
    if (!std::isfinite(l.timeH)) {
      error(at + ".time", "must be a finite number, got " + Num(l.timeH));
    } else if (l.timeH < 0) {
      error(at + ".time", "must be >= 0 hours, got " + Num(l.timeH));
    }
  }
  errors.insert(errors.end(), warnings.begin(), warnings.end());
  return errors;
}

bool Scenario::Dynamic() const {
  if (!losses.empty()) return true;
  for (const Task& t : tasks) {
    if (t.releaseH > 0) return true;
  }
  return false;
}

bool HasErrors(const std::vector<ScenarioIssue>& issues) {
  for (const ScenarioIssue& i : issues) {
    if (i.severity == ScenarioIssue::Severity::kError) return true;
  }
  return false;
}

}  // namespace mrta::sim
