#include "document.h"

#include <algorithm>
#include <stdexcept>

#include "mrta/io/scenario_io.h"
#include "mrta/sim/generators.h"

namespace mrta::studio {

namespace {
constexpr size_t kMaxUndo = 500;
}

std::string FirstError(const sim::Scenario& scenario) {
  for (const sim::ScenarioIssue& issue : sim::Validate(scenario)) {
    if (issue.severity == sim::ScenarioIssue::Severity::kError) return issue.field + ": " + issue.message;
  }
  return "";
}

Document::Document() {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.count = 1;
  Load(sim::Generate(spec), 0, "");
}

void Document::Load(std::vector<sim::Scenario> dataset, int index, std::string path) {
  if (dataset.empty()) throw std::invalid_argument("the dataset holds no scenario");
  m_dataset = std::move(dataset);
  m_index = std::clamp(index, 0, static_cast<int>(m_dataset.size()) - 1);
  m_scenario = m_dataset[m_index];
  m_path = std::move(path);
  m_undo.clear();
  m_redo.clear();
  m_mergeKey.clear();
  m_dirty = false;
  Changed();
}

void Document::SelectScenario(int index) {
  if (index < 0 || index >= static_cast<int>(m_dataset.size()) || index == m_index) return;
  m_dataset[m_index] = m_scenario;
  m_index = index;
  m_scenario = m_dataset[m_index];
  m_undo.clear();
  m_redo.clear();
  m_mergeKey.clear();
  Changed();
}

std::string Document::Apply(const sim::Scenario& edited, const std::string& what, const std::string& mergeKey) {
  const std::string problem = FirstError(edited);
  if (!problem.empty()) return problem;
  if (mergeKey.empty() || mergeKey != m_mergeKey || m_undo.empty()) {
    m_undo.push_back({m_scenario, what});
    if (m_undo.size() > kMaxUndo) m_undo.erase(m_undo.begin());
  }
  m_mergeKey = mergeKey;
  m_redo.clear();
  m_scenario = edited;
  m_dirty = true;
  Changed();
  return "";
}

void Document::Undo() { Move(&m_undo, &m_redo); }

void Document::Redo() { Move(&m_redo, &m_undo); }

void Document::Move(std::vector<Entry>* from, std::vector<Entry>* to) {
  if (from->empty()) return;
  to->push_back({m_scenario, from->back().what});
  m_scenario = std::move(from->back().scenario);
  from->pop_back();
  m_mergeKey.clear();
  m_dirty = true;
  Changed();
}

void Document::Save(const std::string& path) {
  m_dataset[m_index] = m_scenario;
  if (io::IsJsonLines(path)) {
    io::SaveScenarios(path, m_dataset);
  } else if (m_dataset.size() > 1) {
    throw std::invalid_argument(path + ": this dataset holds " + std::to_string(m_dataset.size()) +
                                " scenarios; save it as .jsonl (a .json file holds one scenario)");
  } else {
    io::SaveScenarios(path, {m_scenario});
  }
  m_path = path;
  m_dirty = false;
}

void Document::Changed() { ++m_revision; }

}  // namespace mrta::studio
