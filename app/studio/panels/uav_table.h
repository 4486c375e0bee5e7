// The UAV table (a tab of the Details window): per UAV what it is doing, the range and
// payload left on its tour, tours flown and kits delivered at the playback time. The row
// under the pointer highlights that UAV's tours; a click centres the map on it.
#pragma once

#include "studio_model.h"

namespace mrta::studio {

struct UavTablePanel {
  /// Draws the table into the current window.
  void Draw(StudioModel& model);
};

}  // namespace mrta::studio
