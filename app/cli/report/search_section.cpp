// Section 6 of `mrta report`: test-time search (docs/search.md). Completion against the
// CPU time spent per mission, 200 tasks and 5 UAVs (the setting greedy decoding leaves
// the most on): the pooled CAM greedily, best-of-K at t = 0.5 for several K, and one
// anytime search per mission read at each budget.
#include <algorithm>
#include <cstdio>

#include "cli/common.h"
#include "cli/report/figures.h"
#include "cli/report/markdown.h"
#include "cli/report/text.h"
#include "mrta/eval/parallel.h"
#include "mrta/infer/policy.h"
#include "mrta/infer/search.h"
#include "mrta/sim/evaluate.h"

namespace mrta::cli::report {

namespace {

/// The setting of the section: the authors' 200 tasks flown by 5 UAVs.
constexpr Setting kSearchSetting{200, 5};

/// One point of a curve: mean CPU seconds per mission, mean completion %, mean cost.
struct CurvePoint {
  double seconds = 0, completionPct = 0, cost = 0;
  int full = 0;
};

CurvePoint Mean(const std::vector<sim::Outcome>& outcomes, const std::vector<double>& seconds) {
  CurvePoint p;
  for (size_t i = 0; i < outcomes.size(); ++i) {
    p.seconds += seconds[i];
    p.completionPct += 100.0 * outcomes[i].completed / outcomes[i].tasks;
    p.cost += outcomes[i].cost;
    p.full += outcomes[i].completed == outcomes[i].tasks;
  }
  const double n = static_cast<double>(std::max<size_t>(1, outcomes.size()));
  p.seconds /= n, p.completionPct /= n, p.cost /= n;
  return p;
}

/// Flies `policy` on every problem (parallel over missions), timing each mission's thread CPU.
CurvePoint Fly(const sim::Policy& policy, const std::vector<std::shared_ptr<const sim::Problem>>& problems,
               int threads) {
  std::vector<sim::Outcome> outcomes(problems.size());
  std::vector<double> seconds(problems.size());
  eval::ParallelWorkers(static_cast<int>(problems.size()), threads, [&](int, const eval::NextIndex& next) {
    std::unique_ptr<sim::Policy> mine = policy.Clone();
    for (int i = next(); i >= 0; i = next()) {
      sim::Mission m(problems[i]);
      sim::Rng rng = sim::Rng::ForStream(kSeed, static_cast<uint64_t>(i));
      const double t0 = infer::ThreadSeconds();
      outcomes[i] = sim::FlyMission(m, *mine, rng);
      seconds[i] = infer::ThreadSeconds() - t0;
    }
  });
  return Mean(outcomes, seconds);
}

std::string Row(const std::string& label, const std::string& budget, const CurvePoint& p, int missions) {
  return Fmt("| %s | %s | %.4f | %.3f | %.3f | %d/%d |\n", label.c_str(), budget.c_str(), p.seconds, p.completionPct,
             p.cost, p.full, missions);
}

}  // namespace

void ReportWriter::Search() {
  const NetworkFile* cam = nullptr;
  for (const NetworkFile& n : m_networks) {
    if (n.role == "cam-pooled" && n.present) cam = &n;
  }
  m_md += "## 7. Test-time search: completion against the time per mission\n\n";
  if (!cam) {
    m_md += "`cam-pooled.bin` is missing, so there is no search figure.\n\n";
    return;
  }
  std::fprintf(stderr, "mrta report: search, %d tasks, %d UAVs\n", kSearchSetting.tasks, kSearchSetting.robots);
  std::vector<std::shared_ptr<const sim::Problem>> problems = m_eval.Problems(kSearchSetting);
  problems.resize(std::min<size_t>(problems.size(), static_cast<size_t>(m_opt.searchScenarios)));
  const int missions = static_cast<int>(problems.size());
  const std::string spec = "cam:" + cam->path;
  std::string table = "| policy | budget | CPU s per mission | completion % | mean cost | full |\n|---|---:|---:|---:|---:|---:|\n";
  std::string data = "# greedy\n# cpu_s completion_pct cost\n";

  const CurvePoint greedy = Fly(*MakePolicy(spec), problems, m_opt.threads);
  data += Fmt("%s %s %s\n", Number(greedy.seconds).c_str(), Number(greedy.completionPct).c_str(), Number(greedy.cost).c_str());
  table += Row(cam->label + " greedy", "-", greedy, missions);

  data += "\n\n# best-of-K, t=0.5\n# cpu_s completion_pct cost K\n";
  for (int k : m_opt.bestKs) {
    const CurvePoint p = Fly(*MakePolicy(spec + Fmt(",best=%d,t=0.5,threads=1", k)), problems, m_opt.threads);
    data += Fmt("%s %s %s %d\n", Number(p.seconds).c_str(), Number(p.completionPct).c_str(), Number(p.cost).c_str(), k);
    table += Row(cam->label + Fmt(" best-of-%d, t=0.5", k), "-", p, missions);
  }

  // One search per mission, read at every budget (mrta eval --budget).
  infer::SearchSpec search = infer::ParseSearchSpec(spec + ",search=1s");
  const auto points = infer::SweepBudgets(problems, *search.guide, search.options, m_opt.budgets, kSeed, m_opt.threads);
  data += "\n\n# search\n# cpu_s completion_pct cost budget_s\n";
  for (size_t b = 0; b < m_opt.budgets.size(); ++b) {
    std::vector<sim::Outcome> outcomes;
    std::vector<double> seconds;
    for (const auto& mission : points) {
      outcomes.push_back(mission[b].outcome);
      seconds.push_back(mission[b].seconds);
    }
    const CurvePoint p = Mean(outcomes, seconds);
    data += Fmt("%s %s %s %g\n", Number(p.seconds).c_str(), Number(p.completionPct).c_str(), Number(p.cost).c_str(),
                m_opt.budgets[b]);
    table += Row(cam->label + " search", Fmt("%g s", m_opt.budgets[b]), p, missions);
  }
  Write("budget.dat", data);

  m_budgetScript = Fmt(
      "\n# Fig. 7: completion against the CPU time per mission, 200 tasks, 5 UAVs\n@init\n"
      "eval 'set terminal '.TERM.' size 900,520'\nset output \"%s\"\nset logscale x\n"
      "set title \"200 tasks, 5 UAVs, %d scenarios of the authors' test set (paper rules)\"\n"
      "set xlabel \"CPU seconds per mission (one thread)\"\nset ylabel \"mean tasks completed %%\"\nset key bottom right\n"
      "plot \"budget.dat\" index 2 using 1:2 with linespoints lw 2 pt 7 lc rgb \"#d62728\" title \"search\", "
      "\"\" index 1 using 1:2 with linespoints lw 2 pt 5 lc rgb \"#17becf\" title \"best-of-K, t=0.5\", "
      "\"\" index 0 using 1:2 with points pt 9 ps 2 lc rgb \"#1f77b4\" title \"greedy\"\n",
      kBudgetPng, missions);
  m_md += Fmt("![Completion against the time per mission](%s)\n\n", kBudgetPng);
  m_md += Fmt("200 tasks, 5 UAVs, the first %d scenarios of the authors' test set, `%s`. CPU seconds are the mission's "
              "thread's (greedy and best-of-K: the whole mission on one thread; the search: one anytime search per "
              "mission, its best plan read at each budget, as `mrta eval --budget`). The search is `search=Ns` with "
              "its defaults (docs/search.md): the 8 symmetries of the square, 16 starts, then branching from the best plan.\n\n",
              missions, cam->role.c_str()) +
          table + "\n";
}

}  // namespace mrta::cli::report
