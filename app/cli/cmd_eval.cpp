// mrta eval: fly every scenario of a dataset with one or more policies; print a table.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli_options.h"
#include "cli/common.h"
#include "cli/progress.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/files.h"
#include "mrta/io/trace_io.h"
#include "mrta/eval/evaluate.h"
#include "mrta/eval/statistics.h"
#include "mrta/infer/policy.h"
#include "mrta/infer/training_range.h"
#include "mrta/sim/evaluate.h"

namespace mrta::cli {

namespace {

/// Warns, per quantity, where the dataset lies outside what a network policy was trained
/// on (infer::TrainingRangeWarnings); nothing for a classical policy.
void WarnOutsideTraining(const std::string& spec, const std::vector<sim::Scenario>& scenarios) {
  const std::optional<infer::NetworkSpec> network = infer::ParseNetworkSpec(spec);
  if (!network) return;
  for (const std::string& w : infer::TrainingRangeWarnings(infer::WeightFile::Read(network->path), scenarios)) {
    std::fprintf(stderr, "mrta: warning: %s: outside its training: %s\n", spec.c_str(), w.c_str());
  }
}

struct EvalOptions {
  std::vector<std::string> policies;
  std::string data;
  int robots = 0;
  std::string rules = "paper";
  std::string trace;
  uint64_t seed = 1;
  int threads = 0;
  std::string against;  // a policy spec: paired comparison columns
  int winSize = 100;    // --against: missions of the bootstrap's draws
  std::vector<double> budgets;  // --budget: CPU seconds per mission, ascending
};

void PrintHeader(const std::string& data, const Dataset& d, const std::string& rules, int width, bool against,
                 int winSize) {
  const sim::Scenario& s0 = d.scenarios.front();
  std::printf("# %s: %zu scenarios, %d tasks, %d UAVs, range %g km, payload %d, %g km/h, rules %s\n",
              data.c_str(), d.scenarios.size(), s0.NumTasks(), s0.fleet.robots, s0.fleet.rangeKm,
              s0.fleet.capacity, s0.fleet.speedKmh, rules.c_str());
  std::printf("| %-*s | %10s | %11s | %12s | %9s | %11s | %9s | %10s |", width, "policy", "mean cost",
              "median cost", "completion %", "full", "distance km", "decisions", "ms/mission");
  const std::string win = "P(win, " + std::to_string(winSize) + ")";
  if (against) std::printf(" %9s | %8s | %12s | %12s |", "vs ref", "paired t", "better/worse", win.c_str());
  std::printf("\n|%s|%s|%s|%s|%s|%s|%s|%s|", std::string(width + 2, '-').c_str(), "-----------:", "------------:",
              "-------------:", "----------:", "------------:", "----------:", "-----------:");
  if (against) std::printf("%s|%s|%s|%s|", "----------:", "---------:", "-------------:", "-------------:");
  std::printf("\n");
}

/// --budget: each search spec searched once per mission and read at every budget; other
/// policies flown once. One row per (policy, budget).
void SweepBudgets(const EvalOptions& opt, const Dataset& d) {
  int width = 10;
  for (const std::string& spec : opt.policies) width = std::max(width, static_cast<int>(spec.size()));
  const sim::Scenario& s0 = d.scenarios.front();
  std::printf("# %s: %zu scenarios, %d tasks, %d UAVs, rules %s; budgets in CPU seconds per mission, one search "
              "per mission read at each\n",
              opt.data.c_str(), d.scenarios.size(), s0.NumTasks(), s0.fleet.robots, opt.rules.c_str());
  std::printf("| %-*s | %8s | %10s | %11s | %12s | %9s | %11s | %9s | %10s |\n", width, "policy", "budget s", "mean cost",
              "median cost", "completion %", "full", "distance km", "rollouts", "s/mission");
  std::printf("|%s|---------:|-----------:|------------:|-------------:|----------:|------------:|----------:|-----------:|\n",
              std::string(width + 2, '-').c_str());
  auto row = [&](const std::string& name, const std::string& budget, const std::vector<sim::MissionRecord>& records,
                 double rollouts, double seconds) {
    const sim::Summary s = sim::Summarize(records);
    const std::string full = std::to_string(s.fullyCompleted) + "/" + std::to_string(s.missions);
    std::printf("| %-*s | %8s | %10.5f | %11.5f | %12.3f | %9s | %11.3f | %9.1f | %10.4f |\n", width, name.c_str(),
                budget.c_str(), s.meanCost, s.medianCost, s.meanCompletionPct, full.c_str(), s.meanDistanceKm, rollouts,
                seconds);
    std::fflush(stdout);
  };
  for (const std::string& spec : opt.policies) {
    const std::unique_ptr<sim::Policy> policy = MakePolicy(spec);  // validates the spec
    infer::SearchSpec search;
    try {
      search = infer::ParseSearchSpec(spec);
    } catch (const std::invalid_argument&) {
      search.guide = nullptr;  // not a search: flown once
    }
    ProgressBar bar(spec, static_cast<int>(d.problems.size()));
    if (!search.guide) {
      const std::vector<sim::MissionRecord> records = eval::EvaluatePolicy(
          d.problems, *policy, opt.seed, opt.threads, eval::DecisionRecord::kDrop, [&](int done, int) { bar.Update(done); });
      bar.Finish();
      row(spec, "-", records, 0.0, sim::Summarize(records).meanWallMs / 1000.0);
      continue;
    }
    const auto points = infer::SweepBudgets(d.problems, *search.guide, search.options, opt.budgets, opt.seed,
                                            opt.threads, [&](int done, int) { bar.Update(done); });
    bar.Finish();
    for (size_t b = 0; b < opt.budgets.size(); ++b) {
      std::vector<sim::MissionRecord> records(points.size());
      double rollouts = 0, seconds = 0;
      for (size_t i = 0; i < points.size(); ++i) {
        records[i].outcome = points[i][b].outcome;
        rollouts += points[i][b].rollouts;
        seconds += points[i][b].seconds;
      }
      const double n = static_cast<double>(points.size());
      char budget[32];
      std::snprintf(budget, sizeof budget, "%g", opt.budgets[b]);
      row(spec, budget, records, rollouts / n, seconds / n);
    }
  }
}

}  // namespace

void RegisterEval(CLI::App& app) {
  auto opt = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "Evaluate policies on a dataset");
  cmd->add_option("--policy,-p", opt->policies, "policy (repeatable): " + PolicyHelp())->required();
  cmd->add_option("--data,-d", opt->data, "scenario file (.jsonl or .json)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--robots,-r", opt->robots, "override every scenario's fleet size")->check(mrta::app::Within(1, sim::kMaxRobots));
  cmd->add_option("--rules", opt->rules, "paper | authors-code")->capture_default_str();
  cmd->add_option("--trace", opt->trace, "write the decisions of every mission (JSON Lines; - for standard output)")
      ->check(mrta::app::NonEmptyPath());
  cmd->add_option("--seed", opt->seed, "seed of the stochastic policies")->capture_default_str();
  cmd->add_option("--threads,-j", opt->threads, "worker threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--against", opt->against,
                  "a reference policy (as --policy): per policy, the reference's mean cost minus its own (positive: "
                  "better), Student's paired t statistic of that difference per mission, and the missions it "
                  "costs less / more on, and the bootstrap probability that its mean cost over --win-size missions "
                  "drawn from this set is lower (10,000 draws, --seed)");
  cmd->add_option("--win-size", opt->winSize, "--against: missions per bootstrap draw (a test set's size)")
      ->check(mrta::app::Within(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--budget", opt->budgets,
                  "search policies (,search=...): CPU seconds per mission, ascending (e.g. 0.1,0.3,1); one search "
                  "per mission, its best plan read at each budget; the table gets a row per budget")
      ->delimiter(',')
      ->check(mrta::app::Positive());
  cmd->callback([opt]() {
    const sim::RuleSet rules = ParseRules(opt->rules);
    if (!opt->budgets.empty()) {
      if (!opt->against.empty() || !opt->trace.empty()) throw std::invalid_argument("--budget takes no --against or --trace");
      if (!std::is_sorted(opt->budgets.begin(), opt->budgets.end()) ||
          std::adjacent_find(opt->budgets.begin(), opt->budgets.end()) != opt->budgets.end()) {
        throw std::invalid_argument("--budget: the budgets must be ascending");
      }
      SweepBudgets(*opt, LoadDataset(opt->data, opt->robots, rules));
      return;
    }
    std::vector<std::unique_ptr<sim::Policy>> policies;
    for (const std::string& spec : opt->policies) policies.push_back(MakePolicy(spec));
    const std::unique_ptr<sim::Policy> reference = opt->against.empty() ? nullptr : MakePolicy(opt->against);
    std::vector<std::string> specs = opt->policies;
    if (reference) specs.push_back(opt->against);
    // Nothing is written onto what is read: the dataset, a policy's weight file.
    std::vector<mrta::app::NamedPath> inputs = {{"--data", opt->data}};
    for (const std::string& spec : specs) {
      if (const std::optional<infer::NetworkSpec> network = infer::ParseNetworkSpec(spec)) {
        inputs.push_back({"--policy", network->path});
      }
    }
    const std::string overwrite = mrta::app::OutputOverInput({{"--trace", opt->trace}}, inputs);
    if (!overwrite.empty()) throw std::invalid_argument(overwrite);
    const Dataset d = LoadDataset(opt->data, opt->robots, rules);
    for (const std::string& spec : specs) WarnOutsideTraining(spec, d.scenarios);
    if (reference && d.problems.size() < 2) {
      throw std::invalid_argument("--against: " + opt->data + " has " + std::to_string(d.problems.size()) +
                                  " scenario; a paired comparison needs at least 2");
    }

    int width = 10;
    for (const auto& policy : policies) width = std::max(width, static_cast<int>(policy->Name().size()));
    std::vector<double> referenceCosts;
    double referenceMean = 0;
    if (reference) {
      ProgressBar bar(reference->Name() + " (reference)", static_cast<int>(d.problems.size()));
      const std::vector<sim::MissionRecord> records = eval::EvaluatePolicy(
          d.problems, *reference, opt->seed, opt->threads, eval::DecisionRecord::kDrop, [&](int done, int) { bar.Update(done); });
      bar.Finish();
      for (const sim::MissionRecord& r : records) referenceCosts.push_back(r.outcome.cost);
      referenceMean = sim::Summarize(records).meanCost;
      std::printf("# reference %s: mean cost %.5f\n", reference->Name().c_str(), referenceMean);
    }
    PrintHeader(opt->data, d, opt->rules, width, reference != nullptr, opt->winSize);
    std::string traces;
    for (const auto& policy : policies) {
      ProgressBar bar(policy->Name(), static_cast<int>(d.problems.size()));
      const std::vector<sim::MissionRecord> records = eval::EvaluatePolicy(
          d.problems, *policy, opt->seed, opt->threads,
          opt->trace.empty() ? eval::DecisionRecord::kDrop : eval::DecisionRecord::kKeep,
          [&](int done, int) { bar.Update(done); });
      bar.Finish();
      const sim::Summary s = sim::Summarize(records);
      const std::string full = std::to_string(s.fullyCompleted) + "/" + std::to_string(s.missions);
      std::printf("| %-*s | %10.5f | %11.5f | %12.3f | %9s | %11.3f | %9.1f | %10.3f |", width,
                  policy->Name().c_str(), s.meanCost, s.medianCost, s.meanCompletionPct,
                  full.c_str(), s.meanDistanceKm, s.meanDecisions, s.meanWallMs);
      if (reference) {
        std::vector<double> costs;
        int better = 0, worse = 0;
        for (size_t i = 0; i < records.size(); ++i) {
          costs.push_back(records[i].outcome.cost);
          better += costs[i] < referenceCosts[i];
          worse += costs[i] > referenceCosts[i];
        }
        const std::string count = std::to_string(better) + "/" + std::to_string(worse);
        std::printf(" %9.5f | %8.2f | %12s | %12.4f |", referenceMean - s.meanCost,
                    eval::PairedT(referenceCosts, costs), count.c_str(),
                    eval::BootstrapWinProbability(referenceCosts, costs, opt->winSize, eval::kWinResamples, opt->seed));
      }
      std::printf("\n");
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
