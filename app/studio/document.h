// The scenario being edited: the dataset it came from, its file, undo and redo, and the
// checks that refuse an invalid edit. No UI here, so the tests can drive it directly.
#pragma once

#include <string>
#include <vector>

#include "mrta/sim/scenario.h"

namespace mrta::studio {

class Document {
 public:
  Document();

  const sim::Scenario& scenario() const { return m_scenario; }
  /// Replaces everything (a new file or generated set); clears the history.
  void Load(std::vector<sim::Scenario> dataset, int index, std::string path);
  /// Switches to scenario `index` of the dataset (unsaved edits go to the dataset first).
  void SelectScenario(int index);

  /// Applies an edit if the result is valid (sim::Validate reports no error): pushes the
  /// previous state for undo and returns "". Otherwise leaves everything unchanged and
  /// returns the first problem, "tasks[3].deadline: must be > 0".
  /// `mergeKey` non-empty: consecutive edits with the same key (one drag) undo as one.
  std::string Apply(const sim::Scenario& edited, const std::string& what, const std::string& mergeKey = "");
  /// Ends the current merge run (mouse released).
  void EndMerge() { m_mergeKey.clear(); }

  bool CanUndo() const { return !m_undo.empty(); }
  bool CanRedo() const { return !m_redo.empty(); }
  std::string UndoLabel() const { return m_undo.empty() ? "" : m_undo.back().what; }
  std::string RedoLabel() const { return m_redo.empty() ? "" : m_redo.back().what; }
  void Undo();
  void Redo();

  /// Writes the dataset (JSONL) or a one-scenario document (JSON) atomically; throws on
  /// failure, and for a .json path when the dataset holds several scenarios.
  void Save(const std::string& path);
  const std::string& path() const { return m_path; }
  bool dirty() const { return m_dirty; }
  /// Bumped by every change of scenario(): the planner re-plans when it moves.
  uint64_t revision() const { return m_revision; }

  const std::vector<sim::Scenario>& dataset() const { return m_dataset; }
  int index() const { return m_index; }

 private:
  struct Entry {
    sim::Scenario scenario;
    std::string what;
  };
  void Changed();
  /// Undo / redo: the top of `from` becomes the scenario, the scenario goes onto `to`.
  void Move(std::vector<Entry>* from, std::vector<Entry>* to);

  sim::Scenario m_scenario;
  std::vector<sim::Scenario> m_dataset;
  int m_index = 0;
  std::string m_path;
  std::vector<Entry> m_undo, m_redo;
  std::string m_mergeKey;
  bool m_dirty = false;
  uint64_t m_revision = 1;
};

/// The first error of sim::Validate as "field: message", or "".
std::string FirstError(const sim::Scenario& scenario);

}  // namespace mrta::studio
