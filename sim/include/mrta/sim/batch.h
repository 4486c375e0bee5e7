// Many missions stepped together, for training: one decision per unfinished mission per
// Step(). The missions are ordinary Mission values (the same rules code); stepping
// allocates nothing.
#pragma once

#include <memory>
#include <vector>

#include "mrta/sim/mission.h"

namespace mrta::sim {

class MissionBatch {
 public:
  explicit MissionBatch(const std::vector<std::shared_ptr<const Problem>>& problems);

  int Size() const { return static_cast<int>(m_missions.size()); }
  Mission& operator[](int b) { return m_missions[b]; }
  const Mission& operator[](int b) const { return m_missions[b]; }

  /// Resets every mission to t = 0.
  void Reset();
  /// Number of missions not yet done.
  int NumActive() const { return m_active; }
  bool AllDone() const { return m_active == 0; }
  /// Applies actions[b] to every unfinished mission b (entries of finished missions are
  /// ignored). Throws std::logic_error on an infeasible action.
  void Step(const int* actions);

 private:
  std::vector<Mission> m_missions;
  int m_active = 0;
};

}  // namespace mrta::sim
