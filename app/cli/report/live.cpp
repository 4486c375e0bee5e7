// The live-mission section of `mrta report` (markdown.h): dynamic flood sets flown by every
// greedy policy, each against its clairvoyant self and, paired, against `slack`.
#include <cmath>
#include <cstdio>
#include <iterator>
#include <string>
#include <vector>

#include "cli/report/markdown.h"
#include "cli/report/text.h"
#include "mrta/eval/statistics.h"
#include "mrta/sim/generators.h"

namespace mrta::cli::report {

namespace {

/// The paired comparison of a policy with `slack` counts as a win beyond this |t|.
constexpr double kWinT = 1.96;
/// The classical policy the learned ones are compared with, mission by mission.
constexpr const char* kReference = "slack";

std::string Cell(const Evaluator::Result& r) {
  return r.ran ? Fmt("%.4f (%.2f %%)", r.summary.meanCost, r.summary.meanCompletionPct) : "n/a";
}

double MeanDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (size_t i = 0; i < a.size(); ++i) d += a[i] - b[i];
  return a.empty() ? NAN : d / static_cast<double>(a.size());
}

}  // namespace

void ReportWriter::Live() {
  const Candidate* slack = nullptr;
  for (const Candidate& c : m_greedy) {
    if (c.label == kReference) slack = &c;
  }
  m_md += "## 5. Live missions\n\n";
  m_md += Fmt("Fresh dynamic flood scenarios, %d per setting (`mrta gen -g flood -n %d -s %llu -c %d --robots R "
              "--known %g --losses L`): %g %% of the victims are known at t = 0, the others are reported as the "
              "water reaches them (at the latest %g h before their deadline), and L UAVs are lost per mission on "
              "average. *Clairvoyant* flies the same policy on the same scenarios with every victim known at "
              "t = 0 and the same losses: the price of not knowing is live minus clairvoyant cost. *Against %s*: "
              "the mean paired difference of cost, mission by mission, and its t statistic (negative: better than "
              "%s; a win beyond |t| = %.2f). Mean cost (mean tasks completed %%); the lowest live cost of each "
              "setting in bold.\n\n",
              m_opt.scenarios, kLiveTasks, static_cast<unsigned long long>(kLiveSeed), m_opt.scenarios,
              kLiveKnownShare, 100.0 * kLiveKnownShare, sim::kReportLeadH, kReference, kReference, kWinT);
  // Per network: in how many settings it beats every classical policy (and slack, paired).
  std::vector<int> wins(m_greedy.size(), 0);
  for (const Setting& s : kLive) {
    std::fprintf(stderr, "mrta report: live missions, %d tasks, %d UAVs, %g losses\n", s.tasks, s.robots, s.losses);
    const Evaluator::Result* reference = slack ? &m_eval.Get(s, *slack) : nullptr;
    double bestClassical = INFINITY;
    for (const Candidate& c : m_greedy) {
      const Evaluator::Result& r = m_eval.Get(s, c);
      if (!c.network && r.ran) bestClassical = std::min(bestClassical, r.summary.meanCost);
    }
    std::vector<std::vector<std::string>> rows;
    size_t best = m_greedy.size();
    for (size_t i = 0; i < m_greedy.size(); ++i) {
      const Candidate& c = m_greedy[i];
      const Evaluator::Result& live = m_eval.Get(s, c);
      const Evaluator::Result& known = m_eval.Get(Clairvoyant(s), c);
      std::vector<std::string> row{c.label, Cell(live), Cell(known), "n/a", "n/a"};
      if (live.ran && known.ran) row[3] = Fmt("%+.4f", live.summary.meanCost - known.summary.meanCost);
      if (live.ran && reference && reference->ran && &c != slack) {
        const std::vector<double> a = Costs(live), b = Costs(*reference);
        const double t = a.size() >= 2 ? eval::PairedT(a, b) : NAN;
        row[4] = Fmt("%+.4f (t = %.2f)", MeanDifference(a, b), t);
        if (c.network && live.summary.meanCost < bestClassical && t < -kWinT) ++wins[i];
      }
      if (live.ran && (best == m_greedy.size() || live.summary.meanCost < m_eval.Get(s, m_greedy[best]).summary.meanCost)) {
        best = i;
      }
      rows.push_back(row);
    }
    if (best < rows.size()) rows[best][1] = "**" + rows[best][1] + "**";
    m_md += Fmt("### %d victims, %d UAVs, %g %s per mission\n\n", s.tasks, s.robots, s.losses,
                s.losses == 1.0 ? "loss" : "losses") +
            MdTable({"policy", "live", "clairvoyant", "price of not knowing", std::string("against ") + kReference},
                    rows) +
            "\n";
  }
  std::string winners;
  for (size_t i = 0; i < m_greedy.size(); ++i) {
    if (wins[i] == static_cast<int>(std::size(kLive))) winners += (winners.empty() ? "" : ", ") + m_greedy[i].label;
  }
  m_md += Fmt("Networks with a lower mean cost than every classical policy and a paired win over %s in all %zu "
              "live settings: %s.\n\n",
              kReference, std::size(kLive), winners.empty() ? "none" : winners.c_str());
}

}  // namespace mrta::cli::report
