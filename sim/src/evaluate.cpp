#include "mrta/sim/evaluate.h"

#include <algorithm>

namespace mrta::sim {

Outcome FlyMission(Mission& mission, Policy& policy, Rng& rng) {
  mission.Reset();
  policy.Begin(mission, rng);
  while (!mission.Done()) mission.Step(policy.Choose(mission, rng));
  return mission.Result();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lo + hi);
}

Summary Summarize(const std::vector<MissionRecord>& records) {
  Summary s;
  s.missions = static_cast<int>(records.size());
  if (records.empty()) return s;
  std::vector<double> costs;
  costs.reserve(records.size());
  for (const MissionRecord& r : records) {
    const Outcome& o = r.outcome;
    costs.push_back(o.cost);
    s.meanCost += o.cost;
    s.meanCompletionPct += 100.0 * o.completed / o.tasks;
    s.fullyCompleted += o.completed == o.tasks;
    s.meanDistanceKm += o.distanceKm;
    s.meanDecisions += o.decisions;
    s.meanWallMs += r.wallMs;
  }
  const double n = static_cast<double>(records.size());
  s.meanCost /= n;
  s.meanCompletionPct /= n;
  s.meanDistanceKm /= n;
  s.meanDecisions /= n;
  s.meanWallMs /= n;
  s.medianCost = Median(std::move(costs));
  return s;
}

}  // namespace mrta::sim
