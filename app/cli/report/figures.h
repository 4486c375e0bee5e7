// The figures of `mrta report`: the gnuplot data files (learning curves, box plots,
// scaling), the script that draws them (report.gp) and running gnuplot on it.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mrta/train/metrics.h"

namespace mrta::cli::report {

/// The figures, in the report folder.
constexpr const char* kLearningPng = "fig4_learning.png";
constexpr const char* kBoxPng = "fig5_boxplots.png";
constexpr const char* kScalingPng = "fig6_scaling.png";
constexpr const char* kBudgetPng = "fig7_budget.png";

/// One complete epoch of a training log, with the mean cost of its steps.
struct LearningEpoch {
  train::EpochMetrics metrics;
  double meanStepCost = train::kNoValue;  ///< over the epoch's steps (the sampled missions' cost)
};

/// The complete epochs of a trainer's metrics.jsonl (train::ReadMetricsFile), in epoch
/// order; an epoch logged twice (a resumed run) counts with its last line. Empty if the
/// file cannot be read or holds no epoch line.
std::vector<LearningEpoch> ReadLearning(const std::string& path);

/// learning_ROLE.dat: one row per complete epoch.
std::string LearningData(const std::vector<LearningEpoch>& rows);

/// One column per policy, one row per scenario (box_cost.dat, box_completion.dat).
std::string Columns(const std::vector<std::string>& labels, const std::vector<std::vector<double>>& columns);

/// What the report knows of a policy label: its colour in every figure, and what the
/// paper and reference-notes.md report for it at 200 tasks and 20 UAVs ("" if nothing).
struct Look {
  const char* colour;
  const char* published;
};
Look LookOf(const std::string& label);

/// The figures' script, run from the report folder. `learning` lists (label, data file)
/// of the training logs found; `boxLabels` the box-plot columns; `scaling` the labels of
/// the index blocks of scaling.dat.
std::string GnuplotScript(const std::vector<std::pair<std::string, std::string>>& learning,
                          const std::vector<std::string>& boxLabels, const std::vector<std::string>& scaling,
                          int scenarios);

/// Runs `gnuplot report.gp` in `dir`, its output in gnuplot.log (removed when empty).
/// Throws std::runtime_error with gnuplot's first error line when it fails.
void RunGnuplot(const std::string& gnuplot, const std::string& dir);

}  // namespace mrta::cli::report
