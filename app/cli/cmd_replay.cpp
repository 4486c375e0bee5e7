// mrta replay: re-simulate traces and report every broken rule or differing outcome.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "cli/commands.h"
#include "cli_options.h"
#include "cli/common.h"
#include "mrta/io/scenario_io.h"
#include "mrta/io/trace_io.h"

namespace mrta::cli {

namespace {

struct ReplayOptions {
  std::string data;
  std::string trace;
  int robots = 0;
  std::string rules;
  double tolerance = 0.0;
};

/// Replays one trace line; returns the problems found ("" = exact replay).
std::string ReplayOne(const io::TraceRecord& t, const std::shared_ptr<const sim::Problem>& problem,
                      double tol) {
  sim::Mission m(problem);
  for (size_t i = 0; i < t.decisions.size(); ++i) {
    const auto [robot, node] = t.decisions[i];
    const std::string at = "decision " + std::to_string(i) + " [" + std::to_string(robot) + ", " +
                           std::to_string(node) + "]: ";
    if (m.Done()) {
      return at + "the mission already ended at t=" + std::to_string(m.NowH()) + " h (" +
             std::to_string(t.decisions.size() - i) + " extra decisions)";
    }
    if (robot != m.Robot()) {
      return at + "robot " + std::to_string(m.Robot()) +
             " decides next (earliest arrival, lowest index), not robot " + std::to_string(robot);
    }
    const std::string why = m.WhyInfeasible(node);
    if (!why.empty()) return at + "node " + std::to_string(node) + " is infeasible: " + why;
    m.Step(node);
  }
  if (!m.Done()) {
    return "the trace ends after " + std::to_string(t.decisions.size()) +
           " decisions but the mission goes on (robot " + std::to_string(m.Robot()) +
           " decides at t=" + std::to_string(m.NowH()) + " h)";
  }
  const sim::Outcome o = m.Result();
  std::string diff;
  char buf[160];
  if (o.completed != t.completed) {
    std::snprintf(buf, sizeof buf, "completed %d, the trace says %d; ", o.completed, t.completed);
    diff += buf;
  }
  if (std::fabs(o.distanceKm - t.distanceKm) > tol * std::max(1.0, std::fabs(o.distanceKm))) {
    std::snprintf(buf, sizeof buf, "distance %.17g km, the trace says %.17g; ", o.distanceKm, t.distanceKm);
    diff += buf;
  }
  if (std::fabs(o.cost - t.cost) > tol) {
    std::snprintf(buf, sizeof buf, "cost %.17g, the trace says %.17g; ", o.cost, t.cost);
    diff += buf;
  }
  if (!diff.empty()) diff = "outcome differs: " + diff.substr(0, diff.size() - 2);
  return diff;
}

}  // namespace

void RegisterReplay(CLI::App& app) {
  auto opt = std::make_shared<ReplayOptions>();
  CLI::App* cmd = app.add_subcommand("replay", "Re-simulate decision traces and check them against the rules");
  cmd->add_option("--data,-d", opt->data, "the scenario file the traces were flown on")->required()->check(CLI::ExistingFile);
  cmd->add_option("--trace,-t", opt->trace, "trace file written by mrta eval --trace")->required()->check(CLI::ExistingFile);
  cmd->add_option("--robots,-r", opt->robots, "fleet size (default: the trace's \"robots\", else the file's)")
      ->check(mrta::app::Within(1, sim::kMaxRobots));
  cmd->add_option("--rules", opt->rules, "rule set (default: the trace's \"rules\", else paper)");
  cmd->add_option("--tolerance", opt->tolerance, "allowed difference in distance (relative) and cost")
      ->check(mrta::app::AtLeast(0))
      ->capture_default_str();
  cmd->callback([opt]() {
    const std::vector<io::TraceRecord> traces = io::LoadTrace(opt->trace);
    const io::ScenarioFile file = io::LoadScenarios(opt->data);
    // Problems are built per (scenario, robots, rules) on demand: a trace file may mix them.
    std::map<std::tuple<int, int, int>, std::shared_ptr<const sim::Problem>> cache;
    int ok = 0, bad = 0;
    for (size_t line = 0; line < traces.size(); ++line) {
      const io::TraceRecord& t = traces[line];
      const std::string where = opt->trace + ":" + std::to_string(line + 1) + " (scenario " +
                                std::to_string(t.scenario) + ", " + t.policy + ")";
      if (t.scenario < 0 || t.scenario >= static_cast<int>(file.scenarios.size())) {
        std::printf("%s: scenario index out of range (the data has %zu)\n", where.c_str(),
                    file.scenarios.size());
        ++bad;
        continue;
      }
      const std::string ruleText = !opt->rules.empty() ? opt->rules : !t.rules.empty() ? t.rules : "paper";
      sim::RuleSet rules;
      if (!sim::ParseRuleSet(ruleText, &rules)) {
        std::printf("%s: rules '%s' is not paper or authors-code\n", where.c_str(), ruleText.c_str());
        ++bad;
        continue;
      }
      sim::Scenario s = file.scenarios[t.scenario];
      if (opt->robots > 0) {
        s.fleet.robots = opt->robots;
      } else if (t.robots > 0) {
        s.fleet.robots = t.robots;
      }
      if (!t.name.empty() && t.name != s.name) {
        std::printf("%s: the trace names scenario '%s', the data's scenario %d is '%s'\n", where.c_str(),
                    t.name.c_str(), t.scenario, s.name.c_str());
        ++bad;
        continue;
      }
      auto& problem = cache[{t.scenario, s.fleet.robots, static_cast<int>(rules)}];
      if (!problem) problem = std::make_shared<const sim::Problem>(std::move(s), rules);
      const std::string problems = ReplayOne(t, problem, opt->tolerance);
      if (problems.empty()) {
        ++ok;
      } else {
        ++bad;
        std::printf("%s: %s\n", where.c_str(), problems.c_str());
      }
    }
    std::printf("replayed %zu traces: %d exact, %d with errors\n", traces.size(), ok, bad);
    if (bad > 0) ExitCode() = 1;
  });
}

int& ExitCode() {
  static int code = 0;
  return code;
}

}  // namespace mrta::cli
