// The Markdown of `mrta report` (markdown.h).
#include "cli/report/markdown.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "cli/report/figures.h"
#include "cli/report/text.h"
#include "mrta/sim/files.h"

namespace mrta::cli::report {

namespace fs = std::filesystem;

namespace {

std::string CostCell(const Evaluator::Result& r) {
  return r.ran ? Fmt("%.4f (%.2f %%)", r.summary.meanCost, r.summary.meanCompletionPct) : "n/a";
}

}  // namespace

ReportWriter::ReportWriter(const ReportOptions& opt, std::vector<NetworkFile> networks)
    : m_opt(opt),
      m_networks(std::move(networks)),
      m_eval(opt),
      m_greedy(Candidates(m_networks, opt, false, 1)),
      m_all(Candidates(m_networks, opt, true, 1)) {}

void ReportWriter::Write(const std::string& name, const std::string& text) const {
  sim::WriteFileAtomic(m_opt.out + "/" + name, text);
}

// [SECTION] sections

void ReportWriter::Header() {
  std::string temperatures;
  for (double t : m_opt.temperatures) temperatures += (temperatures.empty() ? "" : ",") + Fmt("%g", t);
  const std::string canonical =
      Fmt("mrta report --out %s --policies %s --scenarios %d --best %d --temperatures %s --threads %d",
          m_opt.out.c_str(), m_opt.policies.c_str(), m_opt.scenarios, m_opt.best, temperatures.c_str(), m_opt.threads);
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", &utc);
  std::string commit = CommandLine("git rev-parse --short HEAD");
  if (commit.empty()) {
    commit = "unknown (not a git checkout)";
  } else if (!CommandLine("git status --porcelain --untracked-files=no").empty()) {
    commit += " (with uncommitted changes)";
  }
  m_md += "# MRTA Studio: results\n\n";
  m_md += "Produced by `" + InvokedCommand(canonical) + "` on " + date + ", git commit " + commit + ".\n\n";

  std::string data = "the authors' test sets (their generator, numpy seed 1234), 100 scenarios each";
  if (m_opt.scenarios < kAuthorsScenarios) {
    data = Fmt("the first %d scenarios of the authors' test sets (their generator, numpy seed 1234)", m_opt.scenarios);
  } else if (m_opt.scenarios > kAuthorsScenarios) {
    data = Fmt("%d scenarios of the authors' generator with numpy seed 1234 (not the published 100)", m_opt.scenarios);
  }
  m_md += "Test data: " + data + "; paper rules; the default fleet (range 4 km, payload 10 kits, 10 km/h) with 20 " +
          Fmt("UAVs unless stated. Stochastic policies draw from the stream (seed %llu, scenario); best-of-K keeps "
              "the cheapest of K = %d sampled missions, drawn at temperature 1 unless its row names another "
              "(softmax(log p / t)).\n\n",
              static_cast<unsigned long long>(kSeed), m_opt.best);

  std::vector<std::vector<std::string>> rows;
  for (const NetworkFile& n : m_networks) {
    rows.push_back({"`" + n.role + ".bin`", n.present ? Describe(n.config) : "**missing**: left out below",
                    n.metricsPresent ? "found" : "missing"});
  }
  m_md += "Policies read from `" + m_opt.policies + "`:\n\n" + MdTable({"file", "network", "training log"}, rows, "lll");
  for (const NetworkFile& n : m_networks) {
    if (!n.present) m_md += "\nPolicy `" + n.role + ".bin` is missing; the report covers the policies found.\n";
  }
  m_md += "\n";
}

void ReportWriter::Learning() {
  m_md += "## 1. Learning curves (the paper's Fig. 4)\n\n";
  std::vector<std::vector<std::string>> rows;
  for (const NetworkFile& n : m_networks) {
    if (!n.metricsPresent) continue;
    const std::vector<LearningEpoch> epochs = ReadLearning(n.metricsPath);
    if (epochs.empty()) {
      m_md += "`" + n.role + ".metrics.jsonl` holds no complete epoch yet.\n\n";
      continue;
    }
    Write("learning_" + n.role + ".dat", LearningData(epochs));
    m_learning.emplace_back(n.label, "learning_" + n.role + ".dat");
    const train::EpochMetrics* best = &epochs[0].metrics;
    double seconds = 0;
    int replaced = 0;
    for (const LearningEpoch& r : epochs) {
      if (r.metrics.validationCost < best->validationCost) best = &r.metrics;
      seconds += r.metrics.Seconds();
      replaced += r.metrics.baselineReplaced;
    }
    rows.push_back({n.label, Fmt("%zu", epochs.size()), Fmt("%.4f (epoch %d)", best->validationCost, best->epoch),
                    Fmt("%.3f", best->validationCompletion), Fmt("%d", replaced),
                    Fmt("%.1f", seconds / epochs.size() / 60.0)});
  }
  if (m_learning.empty()) {
    m_md += "No training log with a complete epoch was found, so there is no learning-curve figure.\n\n";
    return;
  }
  m_md += Fmt("![Learning curves](%s)\n\n", kLearningPng);
  m_md += MdTable({"policy", "epochs", "best validation cost", "completion % at best", "baseline replacements",
                   "minutes per epoch"},
                  rows);
  m_md += "\nValidation: greedy missions on the trainer's fixed validation set (its own training distribution: "
          "the pooled networks' mix task counts and fleet sizes, assets/policies/README.md, so their curves are not "
          "comparable with the others). "
          "Training cost: the mean over an epoch's steps of the sampled missions' cost. The paper (200 epochs "
          "logged, authors' code) reports converged greedy costs J* of 0.0286 (CAM) and 0.0933 (AM) on its "
          "baseline set, where J > 0 is the fraction of tasks missed; CAM reached AM's best cost after 7 epochs "
          "and converged in 35, AM in 73; an epoch of 10,000 instances took about 10.2 min (CAM) and 12.5-13.5 min "
          "(AM) on V100 GPUs. Costs here follow the paper rules: the missed fraction when a task is missed, "
          "-exp(-d^2) when all are completed.\n\n";
}

void ReportWriter::Headline() {
  std::vector<std::vector<double>> costs, completions;
  std::vector<std::vector<std::string>> rows;
  for (const Candidate& c : m_greedy) {
    const Evaluator::Result& r = m_eval.Get(kHeadline, c);
    if (!r.ran) continue;
    m_boxLabels.push_back(c.label);
    costs.push_back(Costs(r));
    completions.push_back(CompletionsPct(r));
    const sim::Summary& s = r.summary;
    rows.push_back({c.label, Fmt("%.4f", s.meanCost), Fmt("%.4f", s.medianCost), Fmt("%.3f", s.meanCompletionPct),
                    Fmt("%d/%d", s.fullyCompleted, s.missions), Fmt("%.2f", s.meanDistanceKm),
                    LookOf(c.label).published});
  }
  Write("box_cost.dat", Columns(m_boxLabels, costs));
  Write("box_completion.dat", Columns(m_boxLabels, completions));
  m_md += "## 2. Cost and completion at 200 tasks, 20 UAVs (the paper's Fig. 5)\n\n";
  m_md += Fmt("![Box plots of cost and completion](%s)\n\n", kBoxPng);
  m_md += MdTable({"policy", "mean cost", "median cost", "mean completion %", "fully completed", "mean distance km",
                   "published / reference"},
                  rows, "lrrrrrl");
  m_md += "\nNetworks decode greedily here. Reference figures are quoted from the project's reference notes "
          "(`shared/spec/reference-notes.md`): the paper's converged training costs, and an independent "
          "implementation of the rules measuring the classical heuristics on the 100 scenarios of this test set.\n\n";
}

void ReportWriter::Scaling() {
  std::string data;
  std::vector<std::vector<std::string>> costRows, doneRows;
  for (const Candidate& c : m_greedy) {
    std::vector<std::string> costRow{c.label}, doneRow{c.label};
    std::string block = "# " + c.label + "\n# tasks mean_cost lo hi mean_completion_pct lo hi\n";
    bool any = false;
    for (int tasks : kScalingTasks) {
      const Evaluator::Result& r = m_eval.Get({tasks, 20}, c);
      if (!r.ran) {
        costRow.push_back("n/a");
        doneRow.push_back("n/a");
        continue;
      }
      any = true;
      const MeanCi cost = Ci95(Costs(r)), done = Ci95(CompletionsPct(r));
      block += Fmt("%d %s %s %s %s %s %s\n", tasks, Number(cost.mean).c_str(), Number(cost.mean - cost.half).c_str(),
                   Number(cost.mean + cost.half).c_str(), Number(done.mean).c_str(),
                   Number(done.mean - done.half).c_str(), Number(done.mean + done.half).c_str());
      costRow.push_back(Fmt("%.4f ± %.4f", cost.mean, cost.half));
      doneRow.push_back(Fmt("%.2f ± %.2f", done.mean, done.half));
    }
    costRows.push_back(costRow);
    doneRows.push_back(doneRow);
    if (!any) continue;
    // gnuplot's index blocks are separated by two blank lines.
    data += (m_scalingLabels.empty() ? "" : "\n\n") + block;
    m_scalingLabels.push_back(c.label);
  }
  Write("scaling.dat", data);
  std::vector<std::string> bound{"*upper bound: reachable in time*"};
  for (int tasks : kScalingTasks) bound.push_back(Fmt("%.2f", ReachablePct(m_eval.Problems({tasks, 20}))));
  doneRows.push_back(bound);
  std::vector<std::string> header{"policy"};
  for (int tasks : kScalingTasks) header.push_back(Fmt("%d tasks", tasks));
  m_md += "## 3. Against the number of tasks, 20 UAVs (the paper's Fig. 6)\n\n";
  m_md += Fmt("![Cost and completion against the task count](%s)\n\n", kScalingPng);
  m_md += "Mean cost ± the half-width of its 95 % confidence interval (1.96 sd / √n):\n\n" +
          MdTable(header, costRows) + "\nMean tasks completed %, same intervals:\n\n" + MdTable(header, doneRows) +
          "\nThe networks are the 200-task policies, flown greedily. The paper reports 100 % completion for CAM at "
          "50, 100 and 150 tasks, and for AM at 50 and 100. The upper bound counts the tasks a UAV flying "
          "straight from the depot at t = 0 reaches by their deadline: the others cannot be completed by any "
          "policy, so a policy at the bound completes every task that can be completed.\n\n";
}

void ReportWriter::Harder() {
  const Setting settings[] = {kHeadline, kHarder[0], kHarder[1], kHarder[2]};
  std::vector<std::string> header{"policy"};
  for (const Setting& s : settings) header.push_back(Fmt("%d tasks, %d UAVs", s.tasks, s.robots));
  std::vector<std::vector<std::string>> rows(m_all.size());
  for (size_t i = 0; i < m_all.size(); ++i) rows[i].push_back(m_all[i].label);
  for (const Setting& s : settings) {
    std::fprintf(stderr, "mrta report: %d tasks, %d UAVs\n", s.tasks, s.robots);
    size_t best = m_all.size();
    for (size_t i = 0; i < m_all.size(); ++i) {
      const Evaluator::Result& r = m_eval.Get(s, m_all[i]);
      rows[i].push_back(CostCell(r));
      if (r.ran && (best == m_all.size() || r.summary.meanCost < m_eval.Get(s, m_all[best]).summary.meanCost)) best = i;
    }
    if (best < m_all.size()) rows[best].back() = "**" + rows[best].back() + "**";
  }
  rows.push_back({"*upper bound: reachable in time*"});
  for (const Setting& s : settings) rows.back().push_back(Fmt("(%.2f %%)", ReachablePct(m_eval.Problems(s))));
  m_md += "## 4. Harder settings\n\n";
  m_md += "Mean cost (mean tasks completed %); the lowest mean cost of each setting in bold. The first column "
          "repeats the headline setting for reference. n/a: a paper-context network is built for one fleet "
          "size (see the policies above) and refuses any other.\n\n" +
          MdTable(header, rows) +
          "\nReference (an independent implementation of the rules, reference notes): EDF completes 94.9 % with 10 "
          "UAVs; with 5 UAVs EDF 69.9 % and nearest 83.1 %; with 500 tasks and 20 UAVs EDF 91.9 %.\n\n";
}

void ReportWriter::DecisionTime() {
  std::fprintf(stderr, "mrta report: timing\n");
  double load[1] = {NAN};
  const bool haveLoad = getloadavg(load, 1) == 1;
  std::vector<std::shared_ptr<const sim::Problem>> timed = m_eval.Problems(kHeadline);
  timed.resize(std::min<size_t>(timed.size(), kTimedMissions));
  std::vector<std::vector<std::string>> rows;
  for (const Candidate& c : m_all) {
    if (!m_eval.Get(kHeadline, c).ran) continue;
    const Timing t = TimePolicy(*c.policy, timed);
    rows.push_back({c.label, Fmt("%.2f", t.decisionUs), Fmt("%.3f", t.beginMs), Fmt("%.3f", t.missionMs),
                    Fmt("%.1f", t.decisions)});
  }
  const std::string cpu = CommandLine("grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'");
  m_md += "## 6. Decision time\n\n";
  m_md += Fmt("Single thread, 200 tasks and 20 UAVs, medians over %zu missions, on this machine: %u cores%s%s. ",
              timed.size(), std::max(1u, std::thread::hardware_concurrency()), cpu.empty() ? "" : ", ", cpu.c_str());
  if (haveLoad) {
    m_md += Fmt("The 1-minute load average was %.2f when timing started (other work slows these figures). ", load[0]);
  }
  m_md += "Per decision: one call to the policy; setup: once per mission (a network encodes the scenario; best-of-K "
          "flies its K samples there, on one thread); mission: all of it, the simulator's steps included.\n\n" +
          MdTable({"policy", "per decision µs", "setup ms", "per mission ms", "decisions"}, rows) +
          "\nThe paper reports 2.3-2.4 ms per robot decision on its GPUs.\n\n";
}

size_t ReportWriter::Finish(const std::string& gnuplot) {
  Write("results.csv", m_eval.Csv());
  Write("live.csv", m_eval.LiveCsv());
  Write("report.gp", GnuplotScript(m_learning, m_boxLabels, m_scalingLabels, m_opt.scenarios) + m_budgetScript);
  RunGnuplot(gnuplot, m_opt.out);
  std::vector<std::string> pngs{kBoxPng, kScalingPng};
  if (!m_learning.empty()) pngs.push_back(kLearningPng);
  if (!m_budgetScript.empty()) pngs.push_back(kBudgetPng);
  for (const std::string& png : pngs) {
    const std::string path = m_opt.out + "/" + png;
    if (!fs::is_regular_file(path) || fs::file_size(path) == 0) throw std::runtime_error("gnuplot did not write " + path);
  }
  m_md += "## Files\n\n`results.csv` (every mission flown on the authors' sets: its results, no wall times), `live.csv` "
          "(the same for the live missions), `box_cost.dat`, `box_completion.dat`, `scaling.dat`, `budget.dat`, "
          "`learning_*.dat` and `report.gp` (run `gnuplot report.gp` here to redraw the figures).\n";
  Write("README.md", m_md);
  return pngs.size();
}

}  // namespace mrta::cli::report
