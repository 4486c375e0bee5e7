#include "mrta/infer/training_range.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "mrta/infer/features.h"

namespace mrta::infer {

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

/// The span [lo, hi] of a quantity over a dataset.
struct Span {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  /// Outside [min, max], with a relative tolerance for rounding.
  bool Outside(double min, double max) const {
    const double tol = 1e-9;
    return lo < min * (1 - tol) || hi > max * (1 + tol);
  }
  std::string Text() const { return lo == hi ? Num(lo) : Num(lo) + ".." + Num(hi); }
};

std::string Range(double lo, double hi) { return lo == hi ? Num(lo) : Num(lo) + ".." + Num(hi); }

}  // namespace

TrainedRanges TrainedRangesOf(const WeightFile& w) {
  if (w.trained.Recorded()) return w.trained;
  // The shipped recipes' (assets/policies/recipes/*.recipe).
  if (w.config.context == ContextKind::kPaper) return {200, 200, w.config.robots, w.config.robots};
  if (w.config.kind == ModelKind::kAm) return {150, 300, 5, 20};
  return {100, 500, 5, 20};
}

std::vector<std::string> TrainingRangeWarnings(const ModelConfig& config, const TrainedRanges& trained,
                                               const std::vector<sim::Scenario>& scenarios) {
  Span deadline, tasks, robots, range, capacity;
  for (const sim::Scenario& s : scenarios) {
    // The deadline feature as the network sees it (features.h: deadline / tau).
    const Scales scales = ScalesOf(s);
    for (const sim::Task& t : s.tasks) deadline.Add(t.deadlineH / scales.timeH);
    tasks.Add(s.NumTasks());
    robots.Add(s.fleet.robots);
    range.Add(s.fleet.rangeKm / scales.lengthKm);
    capacity.Add(s.fleet.capacity);
  }
  std::vector<std::string> out;
  if (scenarios.empty()) return out;
  if (deadline.Outside(kTrainedDeadlineFeatureMin, kTrainedDeadlineFeatureMax)) {
    out.push_back("deadlines: deadline x speed / (10 x area side), the network's deadline feature, is " +
                  deadline.Text() + "; trained on " + Num(kTrainedDeadlineFeatureMin) + ".." +
                  Num(kTrainedDeadlineFeatureMax) + " (deadlines of 0.1-1 h on a 1 km area at 10 km/h)");
  }
  if (tasks.Outside(trained.tasksMin, trained.tasksMax)) {
    out.push_back("tasks: " + tasks.Text() + ", trained on " + Range(trained.tasksMin, trained.tasksMax));
  }
  if (robots.Outside(trained.robotsMin, trained.robotsMax)) {
    out.push_back("fleet: " + robots.Text() + " UAVs, trained on " + Range(trained.robotsMin, trained.robotsMax) +
                  (config.context == ContextKind::kPaper ? " (a paper context flies no other fleet size)" : ""));
  }
  if (range.Outside(kTrainedRangeSides, kTrainedRangeSides)) {
    out.push_back("range: " + range.Text() + " area sides per tour (fleet.range / area side), trained on " +
                  Num(kTrainedRangeSides));
  }
  if (capacity.Outside(kTrainedCapacity, kTrainedCapacity)) {
    out.push_back("capacity: " + capacity.Text() + " kits per tour, trained on " + Num(kTrainedCapacity));
  }
  return out;
}

std::vector<std::string> TrainingRangeWarnings(const WeightFile& weights, const std::vector<sim::Scenario>& scenarios) {
  return TrainingRangeWarnings(weights.config, TrainedRangesOf(weights), scenarios);
}

}  // namespace mrta::infer
