// A dynamic mission as a policy may see it now (docs/rules.md#dynamic, 12.8): a scenario
// of the known tasks only (the unknown ones absent, not merely masked) and the losses that
// already happened, with a mission on it brought to the real mission's state. Planners
// (the search policy's re-plans, docs/search.md) fly rollouts on it: they cannot see the
// future because it is not there.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mrta/sim/mission.h"

namespace mrta::sim {

/// The known part of a mission at its current decision. Node numbers differ from the
/// real mission's: the known tasks are renumbered 1..K in their original order (so every
/// ascending list, tie-break and deadline order keeps its order); the depot stays 0.
struct KnownMission {
  std::shared_ptr<const Problem> problem;  ///< the known tasks (release times kept), the losses so far
  Mission mission;                          ///< on `problem`, in the real mission's state
  std::vector<int> toOriginal;              ///< restricted node -> real node (size K + 1)
  std::vector<int> toRestricted;            ///< real node -> restricted node, -1 for an unknown task
};

/// Builds the known part of `real` at its current decision: the known tasks keep their
/// positions, deadlines and release times (all at or before now), only the robots already
/// lost keep their losses, the fleet, area and rule set are the same, and the problem's
/// OpenHorizon is now (the real mission did not end before now for want of events, so
/// neither does the known part; after now nothing more comes); the real mission's
/// decisions are then replayed there (mapped), which brings time, robots, tasks and the
/// deciding robot to the same state (events before now replay as they happened), and the
/// state is compared. Throws std::invalid_argument if `real` is done or knows no task,
/// std::logic_error if the replay does not reproduce the state (a simulator bug).
KnownMission RestrictToKnown(const Mission& real);

/// "" if `restricted`, its nodes mapped to the real ones by `toOriginal`, is in the same
/// state as `real`: time, deciding robot, done, decision count, every decision, every robot
/// (node, arrival, range, load, distance, tours, kits delivered, lost, waiting), every known
/// task (state, outcome, robot, time), the feasible nodes, the known version, tasks
/// completed and distance
/// flown; otherwise the first difference, in words. Doubles compare exactly.
std::string CompareKnownState(const Mission& restricted, const Mission& real, const std::vector<int>& toOriginal);

}  // namespace mrta::sim
