// What the networks see of a mission: node features for the encoder and, at each
// decision, the context features. Computed here once for both halves (LibTorch training
// and Eigen inference), so that they are identical by construction.
//
// Normalisation (docs/model.md): lengths in units of s = max(width, height) of the area;
// times in units of tau = 10 s / speed (for the paper's 1 km area at 10 km/h, tau = 1 h,
// so times stay in hours); ranges and payloads as fractions of the fleet's maxima.
#pragma once

#include <vector>

#include "mrta/infer/config.h"
#include "mrta/sim/mission.h"

namespace mrta::infer {

/// The scales of a scenario.
struct Scales {
  double lengthKm = 1.0;  ///< s
  double timeH = 1.0;     ///< tau
};
Scales ScalesOf(const sim::Scenario& scenario);

/// Node features, row-major (N + 1) x 3: the depot (x, y, 0), then each task (x, y, deadline).
std::vector<float> NodeFeatures(const sim::Problem& problem);

/// CAM neighbourhoods: for each task i (row i - 1), the min(k, N - 1) nearest other tasks
/// by location, nearest first, ties to the lower index; row-major N x k_eff node indices (1..N).
/// Exactly the k_eff smallest (squared distance, index) pairs, found through a grid of
/// cells over the tasks: O(N k) for spread tasks instead of O(N^2).
std::vector<int> Neighbours(const sim::Problem& problem, int k);

/// The scenario a dynamic mission's encoder sees (docs/model.md#dynamic-missions): the
/// depot and the tasks with known[node] set (N + 1 flags), in order, released at 0, no
/// losses; `rows` gets each sub-task's node (sub-task s + 1 is node rows[s]).
sim::Scenario KnownScenario(const sim::Problem& problem, const uint8_t* known, std::vector<int>* rows);
/// min(k, N - 1) for N tasks.
int EffectiveNeighbours(int k, int tasks);

/// Context features of the current decision.
struct DecisionFeatures {
  int current = 0;           ///< node the deciding robot stands at
  float own[kOwnFeatures];   ///< time / tau, range / full range, payload / capacity
  /// `paper`: per robot in index order (x / s, y / s, range, payload) of its destination
  /// (its current node once arrived), all 0 for a lost robot: 4 R values. `pooled`: the
  /// count of the others not lost / 20.
  std::vector<float> robots;
  /// `pooled`: per other robot not lost, in index order (x / s, y / s, range, payload,
  /// (arrival - now) / tau): (R - 1 - lost) x kOtherFeatures values.
  std::vector<float> others;
};

/// Fills `out` for mission.Robot() at mission.NowH(). For a `paper` context the
/// mission's fleet must have config.robots robots (std::invalid_argument otherwise).
void ComputeDecisionFeatures(const sim::Mission& mission, const ModelConfig& config, DecisionFeatures* out);

/// Dynamic node features (`slack` decoders), from the float node features (NodeFeatures,
/// row-major nodes x 3) and the decision's time feature own[0]: for every node j, the
/// distance from node `current` in units of s, and for tasks the slack deadline - now -
/// travel time in units of tau (travel time = distance * kTravelPerLength, since tau =
/// 10 s / speed); the depot's slack is 0. LibTorch computes the same on tensors.
constexpr float kTravelPerLength = 0.1f;
void DynamicFeatures(const float* nodeFeatures, int nodes, int current, float timeFeature, float* distance,
                     float* slack);
/// The same at nodes at[0, count) only, node at[i] in column i, columns count..width-1 0.
void DynamicFeaturesAt(const float* nodeFeatures, const int* at, int count, int width, int current, float timeFeature,
                       float* distance, float* slack);

/// The rival flag of `rivals` decoders: for every node j with mask[j], 1 if
/// sim::AnotherRobotSooner (the `slack` policy's penalty test), else 0 (the depot and
/// unmasked nodes: 0). O(N R) per decision; `out` has NumNodes() entries.
void RivalFeatures(const sim::Mission& mission, const uint8_t* mask, float* out);

/// The last-chance flag of `last` decoders: for every task j with mask[j] that the
/// deciding robot reaches in time (sim::ReachableInTime), 1 if no other robot can reach
/// j before its deadline, leaving when it arrives at its destination
/// (its current node once arrived): neither straight (with a kit left, or at the depot,
/// and range for the leg and home) nor through the depot (refilled there, and the task's
/// round trip within the full range). The deciding robot is then the task's last
/// chance: if it flies elsewhere now, only its own later visit could still make it.
/// The depot and unmasked nodes: 0. O(N R) per decision; `out` has NumNodes() entries.
void LastChanceFeatures(const sim::Mission& mission, const uint8_t* mask, float* out);

/// The cover fraction of `cover` decoders, a graded last-chance flag: for every task j
/// with mask[j] that the deciding robot reaches in time (sim::ReachableInTime),
/// 1 / (1 + c), where c is the number of other robots that can reach j before its
/// deadline as LastChanceFeatures tests it (straight, or through the depot). So 1 where
/// the deciding robot is the last chance, 1/2 where one other robot could still go, and
/// 1 / R for a task every robot of an R-robot fleet can reach (at the first take-offs):
/// the feature also carries the fleet size, per task. The depot, unmasked tasks and
/// tasks the deciding robot reaches late: 0. O(N R) per decision; `out` has NumNodes() entries.
void CoverFeatures(const sim::Mission& mission, const uint8_t* mask, float* out);

/// Per robot and task, whether the robot can reach the task before its deadline as
/// LastChanceFeatures tests it (straight, or through the depot), and per task how many
/// robots can, and for the rival flag the earliest straight arrivals (sim::StraightArrivalH):
/// per task the two earliest times of the robots away from the depot with how many arrive
/// at each, and for the robots at (or bound for) the depot, whose order is the same at
/// every task, their two earliest arrival times at it: kept from one decision to the next, so that a decision tests only the
/// robots whose state changed since the previous one (one, in a mission flown decision by
/// decision), O(N) each, instead of every other robot at every task, O(N R). The same
/// counts as the tests themselves, so the same features. One per mission being flown
/// (the networks' Encoding holds one); not thread-safe.
class RobotsInTime {
 public:
  /// Forgets everything (a new problem).
  void Reset();
  /// Brings the counts up to the robots of `mission` (any state of any mission).
  void Update(const sim::Mission& mission);
  /// After Update: how many robots other than `robot` can reach task j in time.
  int Others(int robot, int j) const { return m_count[j] - m_in[static_cast<size_t>(robot) * m_nodes + j]; }
  /// After Update: the earliest sim::StraightArrivalH at task j of a robot other than
  /// `robot` (infinity if none can fly there straight).
  double OthersEarliest(int robot, int j) const;
  /// After Update, at a node j feasible for the deciding robot: its straight arrival
  /// there (hours; sim::ReachableInTime's), and whether that is before the deadline.
  double MineH(int j) const { return m_mine[j]; }
  bool MineInTime(int j) const { return m_mine[j] < m_problem->DeadlineH(j); }

 private:
  struct Snapshot {
    int node = -1, load = 0;
    double arrivalH = 0, rangeKm = 0;
    bool lost = false;
  };
  const sim::Problem* m_problem = nullptr;
  int m_nodes = 0;
  std::vector<Snapshot> m_robots;
  /// The earliest of some times (hours; infinity for none) and how many robots have it,
  /// and the earliest later one and its count.
  struct Earliest {
    double first = 0, second = 0;
    int firstCount = 0, secondCount = 0;
    /// Adds a robot's time.
    void Add(double h);
    /// The same as Add()ing h[0, n) to an empty one, in any order.
    static Earliest Of(const double* h, int n);
    /// The earliest of the others' times, given the robot's own, `mine` (if it is counted).
    double Without(double mine) const { return firstCount == 1 && mine == first ? second : first; }
  };
  /// Robots away from the depot (not lost) are kept per task; those at the depot by time.
  static bool Away(const Snapshot& s) { return s.node > 0 && !s.lost; }
  /// sim::StraightArrivalH of a robot in state `s` at task j.
  double Straight(const Snapshot& s, int j) const;
  /// Robot states `was` (node < 0: none yet) -> `now` in the per-task earliest arrivals.
  void MoveArrivals(const Snapshot& was, const Snapshot& now);
  std::vector<uint8_t> m_in, m_servable;  // m_in: robot-major R x (N + 1)
  std::vector<int> m_count;
  double m_speed = 0, m_fullRangeKm = 0;
  std::vector<double> m_old, m_new;  // scratch: a robot's arrival times before and after
  std::vector<Earliest> m_earliest;  // per task, of the robots Away()
  Earliest m_depot;                  // arrival times at the depot of the robots there (not lost)
  std::vector<uint8_t> m_isStale;    // per task: its earliest times need every robot's again
  /// The robots Away(), packed for the rescans of stale tasks (a column each).
  struct AwayRobots {
    std::vector<double> x, y, arrivalH, rangeKm, loaded;  // loaded: 1 or 0
    void Pack(const sim::Problem& p, const std::vector<Snapshot>& robots);
    int Count() const { return static_cast<int>(x.size()); }
  };
  AwayRobots m_away;
  std::vector<double> m_times;  // scratch: the away robots' times at a task
  std::vector<double> m_mine;   // per node: MineH (at the feasible nodes only)
};

/// LastChanceFeatures, CoverFeatures and RivalFeatures from counts Update()d to
/// `mission`: the same values, O(N) per decision (at nodes of `mask` the mission does not
/// find feasible, the rival flag is the definition's, O(R) each).
void LastChanceFeatures(const sim::Mission& mission, const RobotsInTime& counts, const uint8_t* mask, float* out);
void CoverFeatures(const sim::Mission& mission, const RobotsInTime& counts, const uint8_t* mask, float* out);
void RivalFeatures(const sim::Mission& mission, const RobotsInTime& counts, const uint8_t* mask, float* out);

/// The cover fraction for c other robots (1 / (1 + c)), and back: the count code 1 + c of
/// a fraction (0 for 0), as the trainer's rollouts store it (uint8, c capped at 254).
float CoverFraction(int others);
uint8_t CoverCode(float fraction);

/// The `hat` fleet code of an R-robot fleet: kFleetCodes values max(0, 1 - |R' - a_k| / 5)
/// for the anchors a_k = 5, 10, ..., 30, with R' = R clamped to [5, 30]; they sum to 1.
void FleetHats(int robots, float* out);

/// The nodes the policy may choose at the current decision (config.actions): for
/// `rules` the mission's own feasible set; for `timely` the depot if feasible and the
/// feasible tasks sim::ReachableInTime, or, when that leaves nothing (a robot at the
/// depot whose every feasible task would be late), the rules' set. Reusable buffers;
/// valid until the mission's next Step().
class ActionSet {
 public:
  /// 1 for every node 0..N the policy may choose.
  const uint8_t* Mask() const { return m_mask; }
  /// Those nodes in ascending order.
  sim::NodeSpan Nodes() const { return m_nodes; }
  size_t size() const { return m_nodes.size(); }

  void Compute(const sim::Mission& mission, ActionKind kind);

 private:
  const uint8_t* m_mask = nullptr;
  sim::NodeSpan m_nodes;
  std::vector<uint8_t> m_ownMask;
  std::vector<int> m_ownNodes;
  std::vector<double> m_arrivalH;  // scratch: the deciding robot's arrival at each feasible node
};

}  // namespace mrta::infer
