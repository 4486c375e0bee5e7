// Flying one whole mission with a policy, and the summary of a set of them (the
// parallel evaluator and the paired statistics are in mrta/eval/).
#pragma once

#include <cstdint>
#include <vector>

#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"

namespace mrta::sim {

/// Flies `mission` from Reset() to the end with `policy`; returns the outcome.
/// Throws std::logic_error if the policy returns an infeasible node.
Outcome FlyMission(Mission& mission, Policy& policy, Rng& rng);

/// One evaluated mission.
struct MissionRecord {
  Outcome outcome;
  double wallMs = 0.0;              ///< time spent in FlyMission (single thread)
  std::vector<Decision> decisions;  ///< in order
};

/// Summary of a set of outcomes, as in `mrta eval`'s table.
struct Summary {
  int missions = 0;
  double meanCost = 0.0;
  double medianCost = 0.0;
  double meanCompletionPct = 0.0;  ///< mean over missions of completed / tasks
  int fullyCompleted = 0;          ///< missions with every task completed
  double meanDistanceKm = 0.0;
  double meanDecisions = 0.0;
  double meanWallMs = 0.0;
};

Summary Summarize(const std::vector<MissionRecord>& records);

/// Median of a copy of `values` (mean of the middle two for even sizes); 0 when empty.
double Median(std::vector<double> values);

}  // namespace mrta::sim
