// Flying a policy on many missions at once.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "mrta/sim/evaluate.h"

namespace mrta::eval {

/// Runs `policy` on every problem, in parallel over `threads` (0 = every core) with one
/// Clone() per worker. Scenario i uses Rng::ForStream(seed, i), so the result does not
/// depend on the thread count. Decisions are kept only with DecisionRecord::kKeep.
/// `progress(done, total)` is called from worker threads.
enum class DecisionRecord { kKeep, kDrop };
std::vector<sim::MissionRecord> EvaluatePolicy(const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                                               const sim::Policy& policy, uint64_t seed, int threads,
                                               DecisionRecord decisions = DecisionRecord::kKeep,
                                               const std::function<void(int, int)>& progress = {});

}  // namespace mrta::eval
