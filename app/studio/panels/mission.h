// The Mission window: the policy that flies the map's mission (and how it decodes), the
// planner's state, the mission's metrics at the playback time and at its end, and the
// tasks missed so far (a click centres the map on one).
#pragma once

#include <vector>

#include "studio_model.h"

namespace mrta::studio {

struct MissionPanel {
  /// Draws the window (when shown); changes the policy choice and re-plans.
  void Draw(StudioModel& model);

  /// The tasks the shown plan misses by its end (MissedTasks), kept while the plan is
  /// the same: with 20,000 tasks, finding and sorting them each frame costs milliseconds.
  struct MissedCache {
    std::shared_ptr<const sim::Timeline> plan;  ///< the plan's timeline (held, so never reused)
    std::vector<int> tasks;
  };
  MissedCache missed;
};

}  // namespace mrta::studio
