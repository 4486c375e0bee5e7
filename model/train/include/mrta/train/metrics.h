// The metrics stream of a training run: one JSON line per step and per epoch in
// DIR/metrics.jsonl (docs/training.md#metrics). One typed record, written by the trainer
// and read by the report, the studio's dashboard and the tests. No LibTorch.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace mrta::train {

/// A value absent from a line, or logged as null (a non-finite number).
constexpr double kNoValue = NAN;

/// One training step (one batch).
struct StepMetrics {
  int epoch = 0;
  int64_t step = 0;  ///< steps since the run began, this one included
  int batch = 0;     ///< batches of this epoch, this one included
  int tasks = 0, robots = 0;
  double cost = kNoValue;          ///< mean cost of the missions flown
  double baselineCost = kNoValue;  ///< mean baseline cost (null when imitating)
  double loss = kNoValue, gradNorm = kNoValue, gradNormClipped = kNoValue;
  double learningRate = kNoValue;
  double entropy = kNoValue;        ///< mean policy entropy per decision, nats
  double instancesPerS = kNoValue;  ///< wall-clock throughput
  double imitationAccuracy = kNoValue, imitationMissions = kNoValue;  ///< imitation steps only
  /// Data-parallel runs (written only when worldSize > 1): the ranks, and the seconds
  /// this rank spent in collectives during the step (gradients, costs, the stop flag).
  int worldSize = 1;
  double communicationS = kNoValue;
};

/// One entry of a selection set at the end of an epoch.
struct SelectionMetrics {
  double cost = kNoValue;  ///< mean greedy cost
  int missions = 0;        ///< missions with every task completed
  // With selection_reference only:
  double referenceCost = kNoValue;
  int referenceMissions = 0;
  double win = kNoValue;  ///< bootstrap probability of a lower mean cost than the reference's
};

/// The end of an epoch: baseline test, validation, selection, timing.
struct EpochMetrics {
  int epoch = 0;
  int64_t step = 0;
  double candidateCost = kNoValue, baselineCost = kNoValue, pValue = kNoValue;
  bool baselineReplaced = false;
  double validationCost = kNoValue, validationCompletion = kNoValue;  ///< completion in %
  double bestValidationCost = kNoValue;
  bool policyBest = false;  ///< this epoch wrote policy-best.bin
  // Wall-clock seconds of the epoch's parts.
  double timeSamplingS = kNoValue, timeBaselineS = kNoValue, timeForwardBackwardS = kNoValue;
  double timeOptimizerS = kNoValue, timeBaselineTestS = kNoValue;
  /// Data-parallel runs (written only when worldSize > 1): the ranks, and the seconds
  /// spent in collectives during the epoch (inside the parts' times above).
  int worldSize = 1;
  double timeCommunicationS = kNoValue;
  // A selection set (empty without one).
  std::vector<SelectionMetrics> selection;
  double selectionCost = kNoValue;  ///< mean over the entries
  bool selectionWin = false;        ///< ranked by the weakest win (selection_rule=win)
  double selectionMinWin = kNoValue;
  double bestSelection = kNoValue;  ///< best mean cost, or with selectionWin the best weakest win
  bool hasReference = false;        ///< selection_reference was flown
  bool beatsReference = false;

  /// The sum of the parts' times (what the epoch took, but for validation).
  double Seconds() const;
};

/// One line of the stream.
struct Metric {
  enum class Kind { kStep, kEpoch };
  Kind kind = Kind::kStep;
  StepMetrics step;    ///< kind == kStep
  EpochMetrics epoch;  ///< kind == kEpoch
  std::string json;    ///< the line as written (no newline)

  bool IsStep() const { return kind == Kind::kStep; }
  bool IsEpoch() const { return kind == Kind::kEpoch; }
};

/// The record as a metrics line: {"type":"step"|"epoch", ...}, whole numbers exactly,
/// others with 10 significant digits, non-finite ones as null.
Metric MakeMetric(const StepMetrics& step);
Metric MakeMetric(const EpochMetrics& epoch);

/// Reads one metrics line; false for anything else (a half-written last line, another
/// kind of line). Missing fields keep their defaults.
bool ParseMetric(const std::string& line, Metric* out);

/// Every metrics line of a file, in order (unreadable lines skipped); empty if the file
/// cannot be read.
std::vector<Metric> ReadMetricsFile(const std::string& path);

}  // namespace mrta::train
