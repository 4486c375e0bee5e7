// Selection sets (selection.h).
#include "selection.h"

#include <algorithm>

#include "mrta/eval/evaluate.h"
#include "mrta/eval/statistics.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/policy.h"
#include "problems.h"

namespace mrta::train {

namespace {
// selection_rule=win: a test set's missions per bootstrap draw (the authors' sets hold 100
// scenarios); the draws are eval::kWinResamples, the seed fixed (the same every epoch).
constexpr int kSelectionWinSize = 100;
}  // namespace

Selection::Selection(const TrainConfig& config, int threads, Communicator* comm)
    : m_cfg(config), m_threads(threads), m_comm(comm) {
  for (const SelectionEntry& e : ParseSelection(m_cfg.selection)) {
    io::ScenarioFile file;
    try {
      file = io::LoadScenarios(e.path);
    } catch (const io::InputError& err) {
      throw std::invalid_argument(std::string("selection: ") + err.what());  // names the file and line
    }
    if (file.scenarios.empty()) throw std::invalid_argument("selection " + e.path + ": no scenarios");
    std::vector<ProblemList> parts;
    for (sim::Scenario& s : file.scenarios) {
      if (e.robots > 0) s.fleet.robots = e.robots;
      if (m_cfg.model.context == infer::ContextKind::kPaper && s.fleet.robots != m_cfg.model.robots) {
        throw std::invalid_argument("selection " + e.path + ": scenario '" + s.name + "' has " +
                                    std::to_string(s.fleet.robots) + " robots; this paper-context model flies " +
                                    std::to_string(m_cfg.model.robots) + " (add :" + std::to_string(m_cfg.model.robots) +
                                    " to the entry)");
      }
      auto p = std::make_shared<const sim::Problem>(std::move(s), m_cfg.rules);
      // A part flies together: same task count and fleet size, at most a batch.
      const bool fits = !parts.empty() && static_cast<int>(parts.back().size()) < m_cfg.batch &&
                        parts.back()[0]->NumNodes() == p->NumNodes() && parts.back()[0]->NumRobots() == p->NumRobots();
      if (!fits) parts.emplace_back();
      parts.back().push_back(std::move(p));
    }
    m_sets.push_back(std::move(parts));
  }
  if (m_cfg.selectionReference.empty()) return;
  const std::unique_ptr<sim::Policy> reference = sim::MakeClassicalPolicy(m_cfg.selectionReference);
  for (const std::vector<ProblemList>& set : m_sets) {
    ProblemList all;
    for (const ProblemList& part : set) all.insert(all.end(), part.begin(), part.end());
    const std::vector<sim::MissionRecord> records =
        eval::EvaluatePolicy(all, *reference, 1, m_threads, eval::DecisionRecord::kDrop);
    const sim::Summary flown = sim::Summarize(records);
    m_referenceCost.push_back(flown.meanCost);
    m_referenceMissions.push_back(flown.fullyCompleted);
    std::vector<double> costs;
    for (const sim::MissionRecord& r : records) costs.push_back(r.outcome.cost);
    m_referenceCosts.push_back(std::move(costs));
  }
}

std::optional<double> Selection::Evaluate(const infer::Network& network, EpochMetrics* m) const {
  const bool reference = !m_referenceCost.empty();
  bool beats = true;
  std::vector<double> costs, wins;
  for (size_t i = 0; i < m_sets.size(); ++i) {
    const GreedyResult flown = FlyGreedy(network, m_sets[i], m_threads, m_comm);
    SelectionMetrics e;
    e.cost = Mean(flown.costs);
    e.missions = flown.completeMissions;
    if (reference) {
      e.referenceCost = m_referenceCost[i];
      e.referenceMissions = m_referenceMissions[i];
      e.win = eval::BootstrapWinProbability(m_referenceCosts[i], flown.costs, kSelectionWinSize, eval::kWinResamples, 1);
      beats = beats && e.cost < e.referenceCost && e.missions >= e.referenceMissions;
      wins.push_back(e.win);
    }
    costs.push_back(e.cost);
    m->selection.push_back(e);
  }
  m->selectionCost = Mean(costs);
  m->selectionWin = m_cfg.selectionWin;
  m->selectionMinWin = wins.empty() ? kNoValue : *std::min_element(wins.begin(), wins.end());
  m->hasReference = reference;
  m->beatsReference = beats;
  if (!beats) return std::nullopt;
  return m_cfg.selectionWin ? -m->selectionMinWin : m->selectionCost;
}

}  // namespace mrta::train
