// Flying whole missions with a policy, and the summary statistics of a set of them.
#pragma once

#include <cstdint>
#include <functional>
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

/// Runs `policy` on every problem, in parallel over `threads` (0 = hardware) with one
/// Clone() per thread. Scenario i uses Rng::ForStream(seed, i), so the result does not
/// depend on the thread count. Decisions are kept only if `keepDecisions`.
/// `progress(done, total)` is called from worker threads.
std::vector<MissionRecord> EvaluatePolicy(
    const std::vector<std::shared_ptr<const Problem>>& problems, const Policy& policy,
    uint64_t seed, int threads, bool keepDecisions = true,
    const std::function<void(int, int)>& progress = {});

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

/// Student's paired t statistic of the mean of a[i] - b[i] (equal sizes, at least 2): the
/// mean difference over its standard error. A constant difference gives +-infinity, none 0.
double PairedT(const std::vector<double>& a, const std::vector<double>& b);

/// The bootstrap estimate of the probability that, on `size` missions drawn from the same
/// distribution, the mean of `costs` is lower than that of `reference` (paired: mission i
/// has both costs): the share of `resamples` draws of `size` pairs, with replacement, whose
/// summed difference reference - costs is positive. Unlike the t statistic it keeps the
/// shape of the differences: rare missed tasks (a jump of about 1 in J) and many small
/// distance gains. Deterministic for a seed. Equal sizes of at least 1, size >= 1.
double BootstrapWinProbability(const std::vector<double>& reference, const std::vector<double>& costs, int size,
                               int resamples, uint64_t seed);
/// The draws `mrta eval --against` and the trainer's selection_rule=win use.
constexpr int kWinResamples = 10000;

}  // namespace mrta::sim
