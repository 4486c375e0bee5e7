// mrta eval: fly every scenario of a dataset with one or more policies; print a table.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli/common.h"
#include "cli/progress.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/files.h"
#include "mrta/io/trace_io.h"
#include "mrta/sim/evaluate.h"

namespace mrta::cli {

namespace {

struct EvalOptions {
  std::vector<std::string> policies;
  std::string data;
  int robots = 0;
  std::string rules = "paper";
  std::string trace;
  uint64_t seed = 1;
  int threads = 0;
};

void PrintHeader(const std::string& data, const Dataset& d, const std::string& rules, int width) {
  const sim::Scenario& s0 = d.scenarios.front();
  std::printf("# %s: %zu scenarios, %d tasks, %d UAVs, range %g km, payload %d, %g km/h, rules %s\n",
              data.c_str(), d.scenarios.size(), s0.NumTasks(), s0.fleet.robots, s0.fleet.rangeKm,
              s0.fleet.capacity, s0.fleet.speedKmh, rules.c_str());
  std::printf("| %-*s | %10s | %11s | %12s | %9s | %11s | %9s | %10s |\n", width, "policy", "mean cost",
              "median cost", "completion %", "full", "distance km", "decisions", "ms/mission");
  std::printf("|%s|%s|%s|%s|%s|%s|%s|%s|\n", std::string(width + 2, '-').c_str(), "-----------:", "------------:",
              "-------------:", "----------:", "------------:", "----------:", "-----------:");
}

}  // namespace

void RegisterEval(CLI::App& app) {
  auto opt = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "Evaluate policies on a dataset");
  cmd->add_option("--policy,-p", opt->policies, "policy (repeatable): " + PolicyHelp())->required();
  cmd->add_option("--data,-d", opt->data, "scenario file (.jsonl or .json)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--robots,-r", opt->robots, "override every scenario's fleet size")->check(CLI::Range(1, sim::kMaxRobots));
  cmd->add_option("--rules", opt->rules, "paper | authors-code")->capture_default_str();
  cmd->add_option("--trace", opt->trace, "write the decisions of every mission (JSON Lines)");
  cmd->add_option("--seed", opt->seed, "seed of the stochastic policies")->capture_default_str();
  cmd->add_option("--threads,-j", opt->threads, "worker threads (0 = all cores)")->capture_default_str();
  cmd->callback([opt]() {
    const sim::RuleSet rules = ParseRules(opt->rules);
    std::vector<std::unique_ptr<sim::Policy>> policies;
    for (const std::string& spec : opt->policies) policies.push_back(MakePolicy(spec));
    const Dataset d = LoadDataset(opt->data, opt->robots, rules);

    int width = 10;
    for (const auto& policy : policies) width = std::max(width, static_cast<int>(policy->Name().size()));
    PrintHeader(opt->data, d, opt->rules, width);
    std::string traces;
    for (const auto& policy : policies) {
      ProgressBar bar(policy->Name(), static_cast<int>(d.problems.size()));
      const std::vector<sim::MissionRecord> records = sim::EvaluatePolicy(
          d.problems, *policy, opt->seed, opt->threads, !opt->trace.empty(),
          [&](int done, int) { bar.Update(done); });
      bar.Finish();
      const sim::Summary s = sim::Summarize(records);
      const std::string full = std::to_string(s.fullyCompleted) + "/" + std::to_string(s.missions);
      std::printf("| %-*s | %10.5f | %11.5f | %12.3f | %9s | %11.3f | %9.1f | %10.3f |\n", width,
                  policy->Name().c_str(), s.meanCost, s.medianCost, s.meanCompletionPct,
                  full.c_str(), s.meanDistanceKm, s.meanDecisions, s.meanWallMs);
      std::fflush(stdout);
      if (opt->trace.empty()) continue;
      for (size_t i = 0; i < records.size(); ++i) {
        io::TraceRecord t;
        t.scenario = static_cast<int>(i);
        t.name = d.scenarios[i].name;
        t.policy = policy->Name();
        t.rules = opt->rules;
        t.robots = d.scenarios[i].fleet.robots;
        for (const sim::Decision& dec : records[i].decisions) t.decisions.emplace_back(dec.robot, dec.node);
        t.completed = records[i].outcome.completed;
        t.distanceKm = records[i].outcome.distanceKm;
        t.cost = records[i].outcome.cost;
        traces += io::TraceToJson(t) + "\n";
      }
    }
    if (!opt->trace.empty()) {
      sim::WriteFileAtomic(opt->trace, traces);
      std::fprintf(stderr, "mrta eval: wrote traces to %s\n", opt->trace.c_str());
    }
  });
}

}  // namespace mrta::cli
