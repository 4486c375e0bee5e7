// The evaluation of `mrta report`: the shipped networks found in --policies, the
// policies flown (classical, greedy networks, best-of-K, ablations), the authors' test
// sets, and every (setting, policy) flown once through one Evaluator.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "cli/report/options.h"
#include "mrta/infer/config.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"

namespace mrta::cli::report {

/// One of the shipped network policy files the report looks for, and its training log.
struct NetworkFile {
  std::string role;   ///< app::ShippedPolicy::role: the file's base name
  std::string label;  ///< app::ShippedPolicy::label
  std::string path;
  bool present = false;
  infer::ModelConfig config;
  std::string metricsPath;
  bool metricsPresent = false;
};

/// Looks for the shipped weight files (app::kShippedPolicies: cam.bin, am.bin, …, and their
/// .metrics.jsonl) in `dir`. Throws if `dir` is not a directory or holds none of them; a
/// file that exists but is not a valid weight file is an error (WeightError names it).
std::vector<NetworkFile> FindNetworks(const std::string& dir);

/// A network's architecture in words, for the report's policy table.
std::string Describe(const infer::ModelConfig& c);

/// A policy of the report: a label for tables and figures, and the policy itself.
struct Candidate {
  std::string label;
  std::shared_ptr<const sim::Policy> policy;
  const NetworkFile* network = nullptr;  ///< null for a classical policy; points into the caller's vector
};

/// The classical policies, then each present network greedily and, with `bestOf`, the
/// CAM networks best-of-K and the rules-action networks flown with timely actions.
std::vector<Candidate> Candidates(const std::vector<NetworkFile>& networks, const ReportOptions& opt, bool bestOf,
                                  int bestThreads);

/// Which scenarios a setting flies.
enum class SetKind {
  kAuthors,      ///< the authors' test set of `tasks` tasks
  kLive,         ///< fresh dynamic flood scenarios: half the victims reported during the mission
  kClairvoyant,  ///< the kLive scenarios with every victim known at t = 0 (losses kept)
};

/// A test set: `tasks` tasks of `set`, flown by `robots` UAVs.
struct Setting {
  int tasks = 200;
  int robots = 20;
  SetKind set = SetKind::kAuthors;
  double losses = 0.0;  ///< kLive and kClairvoyant: UAVs lost per mission on average
};

/// The live-mission sets (`mrta gen -g flood -n 200 -s 2407 --known 50 --losses L`):
/// 10 and 20 UAVs, without losses and with one per mission on average.
constexpr int kLiveTasks = 200;
constexpr double kLiveKnownShare = 0.5;
constexpr uint64_t kLiveSeed = 2407;
constexpr Setting kLive[] = {{kLiveTasks, 10, SetKind::kLive, 0.0},
                             {kLiveTasks, 20, SetKind::kLive, 0.0},
                             {kLiveTasks, 10, SetKind::kLive, 1.0},
                             {kLiveTasks, 20, SetKind::kLive, 1.0}};

/// `live` flown with every victim known at t = 0.
Setting Clairvoyant(Setting live);

/// The headline setting (the paper's Fig. 5), the task counts of Fig. 6 (20 UAVs) and
/// the harder settings beyond the headline.
constexpr Setting kHeadline{200, 20};
constexpr int kScalingTasks[] = {50, 100, 150, 200};
constexpr Setting kHarder[] = {{200, 10}, {200, 5}, {500, 20}};

/// Every setting the report flies the greedy policies on, in the order of its tables:
/// the task counts with 20 UAVs, then the harder settings.
std::vector<Setting> ReportSettings();

/// Flies every (setting, policy) once and remembers the result. Not thread-safe (each
/// evaluation uses opt.threads workers itself).
class Evaluator {
 public:
  struct Result {
    bool ran = false;
    std::string why;  ///< when not run: why the policy cannot fly this setting
    std::vector<sim::MissionRecord> records;
    sim::Summary summary;
  };

  explicit Evaluator(const ReportOptions& opt) : m_opt(opt) {}

  /// The authors' test set of `tasks` tasks flown by `robots` UAVs: with at most 100
  /// scenarios, the first ones of the published set (which draws all depots first, so a
  /// smaller count would give other scenarios), else the generator with that count.
  const std::vector<std::shared_ptr<const sim::Problem>>& Problems(Setting s);

  /// The result of `c` on `s`, flown on first use.
  const Result& Get(Setting s, const Candidate& c);

  /// Every mission flown on the authors' sets, one CSV row each: results only, no wall
  /// times (those are in the Markdown's decision-time table), so that a regenerated report
  /// changes only where the results do.
  std::string Csv() const;
  /// The same for the live-mission sets (and their clairvoyant versions).
  std::string LiveCsv() const;

 private:
  /// (set, tasks, robots, losses): the authors' sets sort first, by task count.
  using SetKey = std::tuple<int, int, int, double>;
  static SetKey KeyOf(Setting s) { return {static_cast<int>(s.set), s.tasks, s.robots, s.losses}; }

  const ReportOptions& m_opt;
  std::map<SetKey, std::vector<std::shared_ptr<const sim::Problem>>> m_problems;
  std::map<std::tuple<SetKey, std::string>, Result> m_results;
};

/// Per mission flown: cost, and tasks completed in %.
std::vector<double> Costs(const Evaluator::Result& r);
std::vector<double> CompletionsPct(const Evaluator::Result& r);

/// Mean and the half-width of its 95 % confidence interval, 1.96 sd / sqrt(n).
struct MeanCi {
  double mean = 0.0;
  double half = 0.0;
};
MeanCi Ci95(const std::vector<double>& v);

/// The share of tasks (%) a UAV flying straight from the depot at t = 0 reaches by their
/// deadline (and can fly home from): no policy completes more.
double ReachablePct(const std::vector<std::shared_ptr<const sim::Problem>>& problems);

/// Single-thread medians of one policy on a few missions.
struct Timing {
  double decisionUs = 0.0;  ///< one Choose()
  double beginMs = 0.0;     ///< Begin(): a network's encoding; best-of-K flies its samples here
  double missionMs = 0.0;   ///< the whole mission, simulator steps included
  double decisions = 0.0;   ///< mean per mission
};
Timing TimePolicy(const sim::Policy& proto, const std::vector<std::shared_ptr<const sim::Problem>>& problems);

}  // namespace mrta::cli::report
