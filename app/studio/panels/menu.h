// The studio's commands: the main menu bar (File, Edit, View, Help, and a status line on
// its right) and the keyboard shortcuts that do the same.
#pragma once

#include "studio_model.h"

namespace mrta::studio {

struct MenuBar {
  /// Handles this frame's shortcut keys (none while typing, in a dialog or a popup).
  void HandleShortcuts(StudioModel& model);
  /// Draws the main menu bar.
  void Draw(StudioModel& model);
};

}  // namespace mrta::studio
