// The instances a run trains, tests and validates on: every one a function of the run's
// seed and a stream, so that a resumed run sees the same ones.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/train/config.h"
#include "communicator.h"
#include "rollout.h"

namespace mrta::train {

/// Which fleets a batch draws from: any of the run's, or only those inside / outside the
/// imitation split (imitate_robots_min/max; accumulate alternates them).
enum class FleetSide { kAny, kInside, kOutside };

/// Instances of one batch: a task count and a fleet size drawn from the ranges, then the
/// paper distribution, under the run's rules.
ProblemList MakeProblems(const TrainConfig& c, uint64_t stream, int count, FleetSide side = FleetSide::kAny);

/// Streams of MakeProblems: batches, baseline test sets and the validation set never collide.
uint64_t BatchStream(int epoch, int batch);
uint64_t BaselineStream(int generation, int part);
uint64_t ValidationStream(int part);

/// `count` instances in batch-sized groups (each its own task count and fleet size).
std::vector<ProblemList> MakeSet(const TrainConfig& c, int count, const std::function<uint64_t(int)>& stream);

/// What flying a set greedily gave.
struct GreedyResult {
  std::vector<double> costs;  ///< per mission, in order
  double completion = 0;      ///< % of the tasks completed
  int completeMissions = 0;   ///< missions with every task completed (sim::Summary's fullyCompleted)
};
/// With `comm` (not null) the ranks fly contiguous shares of the set's missions and
/// gather the results: every rank returns what one process flying it all would.
GreedyResult FlyGreedy(const infer::Network& net, const std::vector<ProblemList>& set, int threads,
                       Communicator* comm = nullptr);

/// Every rank's `local` values in rank order (`comm` null: `local`).
std::vector<double> GatherAll(Communicator* comm, const std::vector<double>& local);

/// The mean of `v` (0 when empty).
double Mean(const std::vector<double>& v);

}  // namespace mrta::train
