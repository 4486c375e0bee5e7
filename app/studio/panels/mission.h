// The Mission window: the policy that flies the map's mission (and how it decodes), the
// planner's state, the mission's metrics at the playback time and at its end, and the
// tasks missed so far (a click centres the map on one).
#pragma once

#include "studio_model.h"

namespace mrta::studio {

struct MissionPanel {
  /// Draws the window (when shown); changes the policy choice and re-plans.
  void Draw(StudioModel& model);
};

}  // namespace mrta::studio
