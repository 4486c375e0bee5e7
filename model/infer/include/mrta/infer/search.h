// Test-time search over a policy (docs/search.md): many rollouts of a mission, guided by
// a network (or `slack`), keeping the best complete plan found so far. Anytime: Best()
// is a valid plan after the first rollout, and Step() may be called in slices (the
// studio's jobs, the web page's frames). Deterministic for a seed when the budget is a
// rollout count; a search uses one thread.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/sim/mission.h"

namespace mrta::infer {

/// How long a search runs.
struct SearchBudget {
  enum class Kind { kRollouts, kSeconds };
  Kind kind = Kind::kRollouts;
  int rollouts = 256;    ///< kRollouts: rollouts in all (the greedy ones included)
  double seconds = 1.0;  ///< kSeconds: CPU time of the searching thread
};

/// What a search explores. Defaults: the configuration docs/search.md measured best.
struct SearchOptions {
  SearchBudget budget;
  /// Symmetries of the square used as frames (1 = the scenario as given .. 8): the
  /// network flies each transformed scenario; the plan is flown again on the original.
  /// Ignored (1) for guides that see no coordinates (`slack`).
  int symmetries = 8;
  /// Multiple starts: greedy rollouts whose first decision is forced to the 2nd, 3rd, ...
  /// ranked node (0 = none), in the first frame, after the symmetries' greedy rollouts.
  int starts = 16;
  /// After the greedy rollouts: how the rest of the budget is spent.
  enum class Improve {
    kNone,    ///< nothing more: the search ends after the greedy rollouts and starts
    kBranch,  ///< at a random decision of the best plan, another node (sampled, the plan's
              ///< own excluded), then greedily to the end
    kSample,  ///< at a random decision of the best plan, sampling (t) to the end
    kBeam,    ///< simulation-guided beam search from the start, then kBranch
  };
  Improve improve = Improve::kBranch;
  /// kBranch (and kBeam's branching): while the best plan leaves a task unserved that a
  /// robot could still reach at one of its decisions, this share of the branching
  /// rollouts are repairs instead: that task forced there, then greedily to the end.
  double repair = 0.5;
  double temperature = 1.0;  ///< softmax(score / T) of the sampled decisions
  int beamWidth = 2;         ///< kBeam: states kept per depth
  int beamExpand = 2;        ///< kBeam: children per state, each with a greedy rollout
  /// Which of two plans is better.
  enum class Objective {
    kAuto,    ///< kCost on a whole scenario, kServed on a dynamic problem (a known part)
    kCost,    ///< a lower mission cost, or the same and less distance (BetterOutcome)
    kServed,  ///< more tasks completed; among equals the first found is kept (the
              ///< first greedy rollout's, in the scenario's own frame)
  };
  Objective objective = Objective::kAuto;
};

/// Ranks the nodes of a decision for a search: log-probabilities of a network, or a
/// classical rule's scores. One instance per frame and thread.
class Guide {
 public:
  virtual ~Guide() = default;
  virtual std::string Name() const = 0;
  /// True if its decisions depend on the coordinates (so the symmetries differ).
  virtual bool SeesCoordinates() const = 0;
  /// Prepares for missions on `problem` (a network encodes it). Called once per frame.
  virtual void Prepare(const sim::Problem& problem) = 0;
  /// Prepare in pieces, for searches stepped in pieces (Search::StepPiece): called again
  /// and again with the same problem until it returns true, each call a bounded piece (a
  /// network: an encoder step, Network::EncodeStep); the guide is then as Prepare leaves
  /// it. The default runs Prepare whole.
  virtual bool PrepareStep(const sim::Problem& problem) {
    Prepare(problem);
    return true;
  }
  /// The nodes it may choose at `mission`'s decision (ascending) and their scores,
  /// indexed by node (valid until the next call): greedy is the highest, ties to the
  /// lowest index; sampling draws from softmax(score / T).
  virtual sim::NodeSpan Score(const sim::Mission& mission, const std::vector<float>** scores) = 0;
  /// A fresh, unprepared copy.
  virtual std::unique_ptr<Guide> Clone() const = 0;
};

/// The guide of a network policy: its log-probabilities and its action set.
std::unique_ptr<Guide> MakeNetworkGuide(std::shared_ptr<const Network> network, std::string name);
/// The guide of `slack`: score -20 x its score in hours, over the nodes it chooses among
/// (the tasks reached in time; else the depot; else every feasible task).
std::unique_ptr<Guide> MakeSlackGuide();

/// The best plan so far: the decisions on the original scenario and their outcome.
struct SearchBest {
  std::vector<sim::Decision> decisions;
  sim::Outcome outcome;
  int rollout = 0;        ///< rollouts done when it was found (1 = the first greedy one)
  double seconds = 0.0;   ///< the search's CPU time then
  int symmetry = 0;       ///< the frame whose rollout found it
};

/// True if outcome a is better than b: a lower cost, or the same cost and less distance.
bool BetterOutcome(const sim::Outcome& a, const sim::Outcome& b);

/// One search of one mission, from its start or from a state. A search flies its
/// problem's future, releases and losses included: a policy searches a dynamic mission
/// from its known part only (sim::RestrictToKnown, docs/search.md#dynamic-missions).
class Search {
 public:
  /// A search of the whole mission. Prepares nothing yet: the first Step() encodes the
  /// first frame.
  Search(std::shared_ptr<const sim::Problem> problem, const Guide& guide, SearchOptions options, uint64_t seed);
  /// A search from `root`'s state (copied): every rollout starts there, and Best()'s
  /// decisions begin with root's own. A symmetry is a frame only if root's decisions
  /// replay exactly in it. Throws std::invalid_argument if root is done.
  Search(const sim::Mission& root, const Guide& guide, SearchOptions options, uint64_t seed);
  ~Search();
  Search(const Search&) = delete;
  Search& operator=(const Search&) = delete;

  /// One unit of work: one rollout (a frame's first includes its encoding). Returns
  /// false, doing nothing, once the budget is spent.
  bool Step();
  /// Step() in pieces, for callers that must not run long at a time (the web page's
  /// frames): a piece is a step of a frame's preparation (Guide::PrepareStep), what a
  /// Step does before its rollout, or one decision of that rollout (its last piece offers
  /// it). Returns false, doing nothing, once the budget is spent (checked between Steps:
  /// a Step begun is finished). Pieces and Step() may be mixed, a Step() finishing the
  /// one under way; for a rollout budget the search is the same as with Step() alone,
  /// bit for bit (its Seconds() aside).
  bool StepPiece();
  /// A Step is under way in pieces (StepPiece), not finished yet.
  bool MidStep() const;
  /// Steps until the budget is spent or the search's CPU time reaches `seconds`.
  void RunUntil(double seconds);
  /// Steps until the budget is spent.
  void Run();
  /// The best plan so far; valid (outcome.tasks > 0) after the first Step().
  const SearchBest& Best() const;
  /// Bumped whenever Best() improves.
  int Improvements() const;
  int Rollouts() const;
  /// CPU time of the thread(s) that stepped it, seconds.
  double Seconds() const;
  bool Spent() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

/// What a search had reached at one budget of a sweep.
struct BudgetPoint {
  sim::Outcome outcome;  ///< of the best plan then
  int rollouts = 0;
  double seconds = 0.0;  ///< CPU time spent (the budget, overshot by the last step)
};

/// The anytime curve of a search on many missions: per mission (index i, seeded
/// Rng::ForStream(seed, i).Bits() as a search policy is), one search run up to each of
/// `budgets` (ascending CPU seconds) in turn, with its best outcome at each: result[i][b].
/// `options.budget` is ignored. Missions run in parallel over `threads` (0 = every core),
/// one search per thread; `progress(done, total)` is called from the workers.
std::vector<std::vector<BudgetPoint>> SweepBudgets(const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                                                   const Guide& guide, SearchOptions options,
                                                   const std::vector<double>& budgets, uint64_t seed, int threads,
                                                   const std::function<void(int, int)>& progress = {});

/// The searching thread's CPU time in seconds (wall time where there is no such clock).
double ThreadSeconds();

/// Flies `plan` on `mission` from Reset(): each robot takes its next planned node when
/// it decides; a node the rules refuse there (rounding in a transformed frame) is
/// skipped, and a robot with nothing left flies home (or to its first feasible node).
/// Exact under the mission's rules whatever the plan. Returns the outcome.
sim::Outcome FlyPlan(sim::Mission& mission, const std::vector<sim::Decision>& plan);
/// The same from `mission`'s current state, with plan's decisions from index `from` on
/// (those before are the ones that brought the mission there).
sim::Outcome FlyPlanFrom(sim::Mission& mission, const std::vector<sim::Decision>& plan, size_t from);

}  // namespace mrta::infer
