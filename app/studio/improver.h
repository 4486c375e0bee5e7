// Improve plan: a test-time search (mrta/infer/search.h) of the map's mission in a job of
// its own, in short slices, handing the UI a whole Plan each time the best plan improves.
// The job owns its scenario, problem and search; the UI only starts, stops and polls.
#pragma once

#include <cstdint>
#include <optional>
#include <memory>
#include <string>

#include "live/job.h"
#include "planner.h"

namespace mrta::studio {

/// How the search of Improve plan is reported alongside its plan.
struct ImproveProgress {
  int rollouts = 0;
  int improvements = 0;    ///< times the best plan improved (the first greedy plan counts)
  double seconds = 0.0;    ///< search CPU time
  double startCost = 0.0;  ///< cost of the first (greedy) plan
};

/// A Plan of Improve plan with its progress. Immutable.
struct ImprovedPlan {
  std::shared_ptr<const Plan> plan;
  ImproveProgress progress;
};

/// The search spec Improve plan runs for the policy `choice`: its network (or slack)
/// with a search option; "" with `why` set when the policy cannot guide a search.
std::string ImproveSpec(const PolicyChoice& choice, std::string* why);

/// Runs Improve plan. Owned and called by the UI thread.
class Improver {
 public:
  /// Starts searching `scenario` with `choice`'s guide (replacing a search in progress).
  /// The plans it hands over carry `revision`. Returns "" or why it cannot start.
  std::string Start(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice, uint64_t seed,
                    uint64_t revision);
  /// Stops after the current slice; the last plan stays available.
  void Stop();
  /// A search is running (started and not stopped).
  bool Running() const { return m_running && m_job.Busy(); }
  /// Its job still runs (a stopped search finishes its slice and hands over its last plan).
  bool Busy() const { return m_job.Busy(); }
  /// The newest plan handed over (nullptr before the first), taking in any new one.
  const ImprovedPlan* Latest();
  /// Forgets the last plan (an edit made it describe another scenario).
  void Clear() { m_latest.reset(); }

  /// CPU time of one slice of the search, milliseconds (a frame's share on the web).
  static constexpr double kSliceMs = 8.0;

 private:
  Job<ImprovedPlan> m_job;
  std::optional<ImprovedPlan> m_latest;
  bool m_running = false;
};

}  // namespace mrta::studio
