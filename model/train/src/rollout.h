// Rollouts for training, on the Eigen networks (no LibTorch here): missions flown in
// parallel, with every decision's inputs recorded for the teacher-forced LibTorch pass.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"

namespace mrta::train {

/// The decisions of B missions of one batch (same N tasks and R robots), padded to the
/// longest mission's T decisions. Row-major arrays; padded steps have valid = 0, only
/// the depot feasible and action 0.
struct RolloutBatch {
  int missions = 0, nodes = 0, steps = 0, robotsWidth = 0, others = 0;
  std::vector<int64_t> current;      ///< B x T
  std::vector<float> own;            ///< B x T x 3
  std::vector<float> robots;         ///< B x T x robotsWidth
  std::vector<float> otherFeatures;  ///< B x T x others x 5 (pooled)
  std::vector<uint8_t> feasible;     ///< B x T x (N+1)
  std::vector<uint8_t> rivals;       ///< `rivals`, `last`, `cover` decoders: B x T x (N+1), infer::RivalFeatures
  std::vector<uint8_t> last;         ///< `last`, `cover` decoders: B x T x (N+1), infer::LastChanceFeatures
  std::vector<uint8_t> cover;        ///< `cover` decoders: B x T x (N+1), infer::CoverCode of infer::CoverFeatures
  std::vector<int64_t> actions;      ///< B x T
  std::vector<uint8_t> valid;        ///< B x T
  std::vector<double> cost;          ///< B
  std::vector<int> completed;        ///< B
  std::vector<int> decisions;        ///< B: every decision of the mission, recorded or not
  /// With a teacher: recorded decisions, and those where the network's most probable
  /// node is the teacher's.
  int64_t taught = 0, agreed = 0;
  /// With a teacher: missions with recorded labels (all but the unrescued ones of
  /// Teacher::rescuesOnly).
  int labelledMissions = 0;
  /// Teacher::rescuesOnly: the decisions of the unlabelled (unrescued) missions, which
  /// `decisions` counts but nothing records.
  int64_t unlabelledDecisions = 0;
};

/// Imitation: a classical policy labels every decision with its own choice, recorded as
/// the action; the missions are flown by the teacher (`flyTeacher`, behaviour cloning)
/// or by the network (DAgger: the network's states, the teacher's labels). A label
/// outside the network's action set is not recorded.
/// Self-imitation (`selfSamples` K > 0, no policy): each problem is flown by the network
/// greedily and K times sampling at `selfTemperature` (streams of `seed` of their own);
/// the cheapest of these missions (the greedy one on a tie) is flown again and its
/// choices are the labels. The batch's costs are those of the labelled missions.
/// `rescuesOnly`: a problem is labelled only when that cheapest mission completes more
/// tasks than the greedy one; the others are not flown again or recorded (their cost is
/// the greedy one's).
/// Deviations (`deviations` K > 0, no policy, no self samples): each problem is flown by
/// the network greedily; when that mission misses tasks that some tour could reach, other
/// missions are flown, each the greedy one except at one decision before the latest of
/// those tasks' deadlines, where it takes a missed task (when the network may choose it
/// there) or the runner-up node, and greedy after it: the K such deviations of the
/// smallest log-probability margin to greedy's choice. The best of them (most tasks, then
/// cost) is a rescue when it completes more tasks than greedy: it is flown again and only
/// its deviating decision is recorded, labelled with the deviation's node. Problems
/// without a rescue are not flown again or recorded.
struct Teacher {
  const sim::Policy* policy = nullptr;
  bool flyTeacher = true;
  int selfSamples = 0;
  double selfTemperature = 1.0;
  bool rescuesOnly = false;
  int deviations = 0;
};

/// The encoder's inputs for a batch (same N tasks): node features B x (N+1) x 3 and, for
/// CAM, neighbour node indices B x N x k.
struct EncoderInputs {
  int neighbours = 0;  ///< k (0 for AM)
  std::vector<float> nodeFeatures;
  std::vector<int64_t> neighbourIds;
};
EncoderInputs MakeEncoderInputs(const infer::ModelConfig& config,
                                const std::vector<std::shared_ptr<const sim::Problem>>& problems);

/// Flies every problem with `network`: sampled (temperature 1, stream (seed, b)) when
/// `sample`, else greedy. Records the decisions when `record`. Parallel over `threads`.
/// `embeddings` (B x (N+1) x D, optional) replaces the network's own encoder.
/// `skipForced`: do not record decisions with a single feasible node (their
/// log-probability is exactly 0 and they carry no gradient); the missions are the same.
/// `teacher` (optional): labels the recorded decisions (see Teacher).
RolloutBatch Rollout(const infer::Network& network, const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                     bool sample, uint64_t seed, int threads, bool record, const float* embeddings = nullptr,
                     bool skipForced = false, const Teacher& teacher = {});

}  // namespace mrta::train
