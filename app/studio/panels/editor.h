// The Editor window: the map's tools, undo and redo, the selected task's (or tasks', or
// the depot's) fields, the fleet and the area, generating scenarios, and the file and
// dataset. Every edit goes through the model (checked, undoable, re-planned).
#pragma once

#include "studio_model.h"

namespace mrta::studio {

class EditorPanel {
 public:
  /// Draws the window (when shown).
  void Draw(StudioModel& model);

 private:
  enum class Generator { kPaper, kAuthors, kFlood };  // the combo box's order

  void DrawSelection(StudioModel& model);
  void DrawGenerate(StudioModel& model);
  void DrawFile(StudioModel& model);

  float m_commonDeadlineH = 0.5f;  // set on every task of a multi-selection
  Generator m_generator = Generator::kFlood;
  int m_genTasks = 200, m_genRobots = 20, m_genCount = 10, m_genSeed = 1;
  /// Live variants (paper and flood): % of the victims known at t = 0, UAVs lost per mission.
  float m_genKnownPct = 100.0f, m_genLosses = 0.0f;
  int m_datasetPick = 0;  // the dataset slider, applied when released
  bool m_datasetSliding = false;
};

}  // namespace mrta::studio
