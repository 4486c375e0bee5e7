// Rollouts for training, on the Eigen networks (no LibTorch here): missions flown in
// parallel, with every decision's inputs recorded for the teacher-forced LibTorch pass.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"

namespace mrta::train {

using ProblemList = std::vector<std::shared_ptr<const sim::Problem>>;

/// The decisions of B missions of one batch (same N tasks and R robots), padded to the
/// longest mission's T decisions. Row-major arrays; padded steps have valid = 0, only
/// the depot feasible and action 0.
struct RolloutBatch {
  int missions = 0, nodes = 0, steps = 0, robotsWidth = 0, others = 0;
  std::vector<int64_t> current;      ///< B x T
  std::vector<float> own;            ///< B x T x 3
  std::vector<float> robots;         ///< B x T x robotsWidth
  std::vector<float> otherFeatures;  ///< B x T x others x 5 (pooled), the present ones first, then zeros
  std::vector<int> otherCount;       ///< pooled: B x T, the others present (not lost; padding 0)
  std::vector<uint8_t> feasible;     ///< B x T x (N+1)
  std::vector<uint8_t> rivals;       ///< decoders with the rival flag: B x T x (N+1), infer::RivalFeatures
  std::vector<uint8_t> last;         ///< ... the last-chance flag: B x T x (N+1), infer::LastChanceFeatures
  std::vector<uint8_t> cover;        ///< ... the cover fraction: B x T x (N+1), infer::CoverCode of infer::CoverFeatures
  std::vector<int64_t> actions;      ///< B x T
  /// Dynamic missions (any of the batch): the known sets each mission decided on, in
  /// order, at most `knownSets` a mission; the set of every step (B x T, padding 0) and
  /// each set's known nodes (B x knownSets x (N+1), the depot known; unused sets all
  /// known). knownSets is 0 for a batch of static missions.
  int knownSets = 0;
  std::vector<int> knownSet;
  std::vector<uint8_t> known;
  std::vector<uint8_t> valid;        ///< B x T
  std::vector<double> cost;          ///< B
  std::vector<int> completed;        ///< B
  std::vector<int> decisions;        ///< B: every decision of the mission, recorded or not
  /// With a teacher: recorded decisions, and those where the network's most probable
  /// node is the teacher's.
  int64_t taught = 0, agreed = 0;
  /// With a teacher: missions with recorded labels.
  int labelledMissions = 0;
  /// With a teacher: the decisions that `decisions` counts but nothing records (those of
  /// missions without a lesson, and of a lesson's unrecorded decisions).
  int64_t unlabelledDecisions = 0;
};

/// What a teacher gives one mission: a script of decisions to fly and label, of which
/// only `onlyDecision` is recorded (-1: every one).
struct Lesson {
  std::vector<sim::Decision> script;
  int onlyDecision = -1;
};

/// A mission a teacher left without a lesson: what the batch reports for it.
struct Unlabelled {
  sim::Outcome outcome;
  int decisions = 0;
};

/// A teacher of imitation (docs/training.md#imitation). Thread-safe: one teacher serves
/// every rollout worker.
class Teacher {
 public:
  virtual ~Teacher() = default;
  /// Teachers that label every state as it comes (a classical or network policy): a
  /// labeller of this worker's own; null for teachers of scripted lessons.
  virtual std::unique_ptr<sim::Policy> NewLabeller() const { return nullptr; }
  /// Who flies a labelled mission: true for the teacher's own choices (behaviour
  /// cloning), false for the network, sampling (DAgger: the teacher labels its states).
  virtual bool TeacherFlies() const { return false; }
  /// True for teachers of scripted lessons (Plan), false for labellers of states.
  virtual bool Scripted() const { return false; }
  /// Scripted teachers: the lesson of `problem`, planned with `network` on `encoding`
  /// (encoded for the problem; Plan may use it); nullopt where there is nothing to learn,
  /// with `*unlabelled` the mission to report instead.
  virtual std::optional<Lesson> Plan(const infer::Network& network, const std::shared_ptr<const sim::Problem>& problem,
                                     infer::Encoding* encoding, Unlabelled* unlabelled) const;
};

/// A classical or network policy as the teacher: it labels every decision with its own
/// choice; the missions are flown by it or by the network (`flies`).
enum class Flier { kTeacher, kNetwork };
class PolicyTeacher final : public Teacher {
 public:
  PolicyTeacher(std::unique_ptr<sim::Policy> policy, Flier flies) : m_policy(std::move(policy)), m_flies(flies) {}
  std::unique_ptr<sim::Policy> NewLabeller() const override { return m_policy->Clone(); }
  bool TeacherFlies() const override { return m_flies == Flier::kTeacher; }

 private:
  std::unique_ptr<sim::Policy> m_policy;
  Flier m_flies;
};

/// One-decision repairs (imitate=deviate): each problem is flown by the network greedily;
/// when that mission misses tasks that some tour could reach, other missions are flown,
/// each the greedy one except at one decision before the latest of those tasks'
/// deadlines, where it takes a missed task (when the network may choose it there) or the
/// runner-up node, and greedy after it: the `candidates` such deviations of the smallest
/// log-probability margin to greedy's choice. The best of them (most tasks, then cost) is
/// a lesson when it completes more tasks than greedy: its decisions, of which only the
/// deviating one is recorded, labelled with the deviation's node.
class DeviationTeacher final : public Teacher {
 public:
  explicit DeviationTeacher(int candidates) : m_candidates(candidates) {}
  bool Scripted() const override { return true; }
  std::optional<Lesson> Plan(const infer::Network& network, const std::shared_ptr<const sim::Problem>& problem,
                             infer::Encoding* encoding, Unlabelled* unlabelled) const override;

 private:
  int m_candidates;
};

/// The encoder's inputs for a batch (same N tasks): node features B x (N+1) x 3 and, for
/// CAM, neighbour node indices B x N x k.
struct EncoderInputs {
  int neighbours = 0;  ///< k (0 for AM)
  std::vector<float> nodeFeatures;
  std::vector<int64_t> neighbourIds;
};
EncoderInputs MakeEncoderInputs(const infer::ModelConfig& config, const ProblemList& problems);

/// How a rollout flies and what it records. Defaults: greedy, every core, nothing recorded.
struct RolloutOptions {
  enum class Decode { kGreedy, kSample };
  /// kDecisions: every decision's inputs; kChoices: those with more than one allowed node
  /// (a forced decision has log-probability exactly 0 and no gradient; the missions are
  /// the same).
  enum class Record { kNothing, kDecisions, kChoices };
  Decode decode = Decode::kGreedy;  ///< sampling at temperature 1, stream (seed, b)
  uint64_t seed = 0;
  /// The sampling stream of the first problem (problem b flies on stream firstStream + b):
  /// a rank flying its shard of a batch samples as one process flying the whole batch.
  uint64_t firstStream = 0;
  int threads = 0;                  ///< 0: every core
  Record record = Record::kNothing;
  /// B x (N+1) x D embeddings replacing the network's own encoder for static missions
  /// (optional; not owned). Dynamic missions encode their known tasks with the network.
  const float* embeddings = nullptr;
  /// Labels the recorded decisions (optional; not owned).
  const Teacher* teacher = nullptr;
};

/// Flies every problem with `network`, as `options` say, in parallel.
RolloutBatch Rollout(const infer::Network& network, const ProblemList& problems, const RolloutOptions& options = {});

}  // namespace mrta::train
