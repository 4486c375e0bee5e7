// The Playback window: play, pause, step a decision, jump to either end, the speed, the
// time slider, and the decision at the playback time.
#pragma once

#include "studio_model.h"

namespace mrta::studio {

struct PlaybackPanel {
  /// Draws the window (when shown); changes the model's playback clock.
  void Draw(StudioModel& model);
};

}  // namespace mrta::studio
