// Mission rollouts off the UI thread. The UI asks for a plan (a scenario flown by a
// policy); a job (live/job.h) flies it a slice of a few milliseconds at a time (a Flight)
// and hands over an immutable Plan that the UI reads without locks. A newer request
// supersedes an older one that has not started.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "live/job.h"

#include "mrta/infer/network.h"
#include "mrta/infer/policy.h"
#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"
#include "mrta/sim/timeline.h"

namespace mrta::studio {

/// Which policy flies a mission. Exactly one of the three is used, in this order:
/// `network` (a trainer snapshot), `spec` starting with "cam:"/"am:", else a classical name.
struct PolicyChoice {
  std::string spec = "edf";                        ///< "edf", "cam:FILE", "cam:FILE,best=16" ...
  std::shared_ptr<const infer::Network> network;  ///< a live snapshot (training dashboard)
  infer::DecodeOptions decode;                     ///< how `network` decodes (a spec says it itself)
  std::string label;                               ///< display name ("" = spec)

  std::string Label() const { return label.empty() ? spec : label; }
};

/// Builds the policy (a weight file's network from CachedNetwork); throws std::exception
/// with a readable message.
std::unique_ptr<sim::Policy> MakePolicy(const PolicyChoice& choice);
/// The network `choice` flies (its snapshot, or its spec's file from CachedNetwork);
/// nullptr for a classical policy. Throws as MakePolicy.
std::shared_ptr<const infer::Network> NetworkOf(const PolicyChoice& choice);

/// A mission flown to the end, with everything the UI shows about it. Immutable.
struct Plan {
  uint64_t request = 0;            ///< the request that produced it
  uint64_t revision = 0;           ///< the caller's revision of the scenario it was flown on
  std::string policy;              ///< label of the policy
  std::shared_ptr<const sim::Problem> problem;
  std::shared_ptr<const sim::Timeline> timeline;
  sim::Outcome outcome;
  double planMs = 0.0;             ///< wall time of the whole rollout (incl. Begin)
  double msPerDecision = 0.0;
  std::string error;               ///< non-empty: the policy failed, nothing else is set
  /// A network policy: where the scenario lies outside what it was trained on
  /// (infer::TrainingRangeWarnings), one line per quantity.
  std::vector<std::string> warnings;
};

/// Flies `scenario` with `choice` on the calling thread (paper rules unless told).
std::shared_ptr<const Plan> FlyPlan(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice,
                                    uint64_t seed);

/// A mission flown a slice at a time, so that a runner without threads (the web's) can
/// spread it over frames: each Advance() flies decisions until its budget is spent. A
/// policy's Begin() (a network encoding the scenario) runs a step at a time too
/// (sim::Policy::BeginStep: an attention head of the AM's encoder per step).
/// Best-of-K flies its K sampled missions here, one after another, the way infer's
/// best-of-K policy does (the same random streams, the cheapest kept, ties to the lower
/// sample), so the plan is the one `mrta eval` flies. Used by one thread at a time.
class Flight {
 public:
  /// Copies the inputs; the work starts with the first Advance().
  Flight(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice, uint64_t seed);
  ~Flight();
  Flight(const Flight&) = delete;
  Flight& operator=(const Flight&) = delete;

  /// Flies for about `budgetMs` (at least one decision); true once the plan is finished.
  bool Advance(double budgetMs);
  /// The finished plan (its planMs is the time spent in Advance); nullptr before.
  std::shared_ptr<const Plan> Result() const { return m_result; }

 private:
  struct State;
  /// Reads the weight file, builds its network (a step per call when not cached), then
  /// prepares the mission and the policy; true once ready to fly.
  bool Start();
  void Finish();
  std::unique_ptr<State> m_state;
  std::shared_ptr<const Plan> m_result;
};

/// How long one slice of the studio's jobs flies (ms).
constexpr double kFlightSliceMs = 4.0;

/// Plans on a job of its own: Request() replaces a request that has not started;
/// Latest() is the newest finished plan. Owned and called by one thread (the UI's).
class Planner {
 public:
  /// Asks for a plan; returns its request number (increasing).
  /// `revision` is stored in the plan (the document revision it belongs to).
  uint64_t Request(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice, uint64_t seed = 1,
                   uint64_t revision = 0);
  /// The newest finished plan (nullptr before the first); takes in any that finished since.
  std::shared_ptr<const Plan> Latest();
  /// True while a request is queued or being flown.
  bool Busy() const { return m_job.Busy(); }

 private:
  uint64_t m_next = 0;
  std::shared_ptr<const Plan> m_latest;
  Job<std::shared_ptr<const Plan>> m_job;
};

/// What a UAV is doing at some time of a plan, derived from its legs.
struct UavState {
  double x = 0.0, y = 0.0;      ///< km
  double headingRad = 0.0;      ///< direction of the current or last leg
  bool flying = false;
  double rangeLeftKm = 0.0;     ///< ferry range left on this tour
  int payloadLeft = 0;          ///< kits left on this tour
  int target = -1;              ///< node it flies to (or stands at), -1 before any leg
  int tours = 0;                ///< tours started
  int delivered = 0;            ///< kits delivered so far
  double distanceKm = 0.0;      ///< flown so far
  bool lost = false;            ///< dynamic missions: lost by then (it stays where it fell)
};
UavState UavStateAt(const Plan& plan, int robot, double tH);

/// Mission-wide counts at time t.
struct MissionStateAt {
  int completed = 0, missed = 0, assigned = 0, pending = 0;
  double distanceKm = 0.0;
  int decisions = 0;
};
MissionStateAt MissionAt(const Plan& plan, double tH);

/// Tasks missed by the end of the plan, in order of deadline.
std::vector<int> MissedTasks(const Plan& plan);

}  // namespace mrta::studio
