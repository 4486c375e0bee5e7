// Where a scenario lies outside what a network was trained on. A network flies such a
// scenario without complaint, and often badly (a pooled CAM given one deadline of 1e20 h,
// or a speed of 1000 km/h, returns to the depot after every task): the CLI and the studio
// say so instead, naming the quantity and the trained range.
//
// What every trained network has seen: the trainer's instances (model/train/src/problems.cpp)
// are the paper's distribution, a 1 x 1 km area, 10 km/h, a range of 4 km and 10 kits per
// tour, deadlines in [0.1, 1) h; so the deadline feature (deadline / tau, tau = 10 s / speed,
// docs/model.md) spans [0.1, 1), the range is 4 area sides and the capacity 10. Task counts
// and fleet sizes differ per run: a weight file records them (TrainedRanges, weights.h);
// one that does not (written before they were recorded, or never trained) is taken to
// have the shipped recipes' (assets/policies/recipes/): a paper context 200 tasks and its
// own fleet size; a pooled CAM 100..500 tasks and 5..20 UAVs, a pooled AM 150..300 and 5..20.
#pragma once

#include <string>
#include <vector>

#include "mrta/infer/weights.h"
#include "mrta/sim/scenario.h"

namespace mrta::infer {

/// The training distribution's constants (see the file comment).
constexpr double kTrainedDeadlineFeatureMin = 0.1;
constexpr double kTrainedDeadlineFeatureMax = 1.0;
constexpr double kTrainedRangeSides = 4.0;
constexpr int kTrainedCapacity = 10;

/// `weights.trained` if recorded, else the shipped recipes' ranges for its architecture.
TrainedRanges TrainedRangesOf(const WeightFile& weights);

/// One warning per quantity of `scenarios` (a dataset: the span over all of them) that
/// lies outside what the network was trained on, e.g. "tasks 1000, trained on 100..500";
/// empty when every scenario lies inside. `trained` from TrainedRangesOf.
std::vector<std::string> TrainingRangeWarnings(const ModelConfig& config, const TrainedRanges& trained,
                                               const std::vector<sim::Scenario>& scenarios);
/// The same for a weight file (its recorded ranges, or the defaults).
std::vector<std::string> TrainingRangeWarnings(const WeightFile& weights, const std::vector<sim::Scenario>& scenarios);

}  // namespace mrta::infer
