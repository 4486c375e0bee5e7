// The settings of `mrta report`, shared by its parts (evaluate, figures, markdown, manifest).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mrta::cli::report {

/// What `mrta report` was asked for (its command-line options).
struct ReportOptions {
  std::string out;                          ///< the report folder
  std::string policies = "assets/policies"; ///< where the shipped weight files and logs are
  int scenarios = 100;                      ///< per setting; 100 = the authors' whole test sets
  int best = 16;                            ///< K of best-of-K
  /// Sampling temperatures of best-of-K: one row per temperature.
  std::vector<double> temperatures = {1.0, 0.5};
  int threads = 0;  ///< worker threads, 0 = all cores (timing is single-thread)
  /// Section 6, test-time search (200 tasks, 5 UAVs): the search's budgets (CPU seconds
  /// per mission, ascending), the K of the best-of-K curve, and how many scenarios.
  std::vector<double> budgets = {0.01, 0.03, 0.1, 0.3, 1, 3, 10};
  std::vector<int> bestKs = {4, 16, 64, 256, 1024};
  int searchScenarios = 20;
  /// The manifest to regenerate ("" = none): by default POLICIES/MANIFEST.json when the
  /// report flies the authors' whole test sets.
  std::string manifest;
};

/// The sampling seed of every stochastic policy (as `mrta eval`'s default).
constexpr uint64_t kSeed = 1;
/// The authors' test sets: their generator with numpy's seed 1234, 100 scenarios.
constexpr int kAuthorsScenarios = 100;
/// Missions timed per policy for the decision-time table.
constexpr int kTimedMissions = 20;

}  // namespace mrta::cli::report
