// Rollouts for training, on the Eigen networks (no LibTorch here): missions flown in
// parallel, with every decision's inputs recorded for the teacher-forced LibTorch pass.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/sim/mission.h"

namespace mrta::train {

/// The decisions of B missions of one batch (same N tasks and R robots), padded to the
/// longest mission's T decisions. Row-major arrays; padded steps have valid = 0, only
/// the depot feasible and action 0.
struct RolloutBatch {
  int missions = 0, nodes = 0, neighbours = 0, steps = 0, robotsWidth = 0, others = 0;
  std::vector<float> nodeFeatures;   ///< B x (N+1) x 3
  std::vector<int64_t> neighbourIds; ///< B x N x k
  std::vector<int64_t> current;      ///< B x T
  std::vector<float> own;            ///< B x T x 3
  std::vector<float> robots;         ///< B x T x robotsWidth
  std::vector<float> otherFeatures;  ///< B x T x others x 5 (pooled)
  std::vector<uint8_t> feasible;     ///< B x T x (N+1)
  std::vector<int64_t> actions;      ///< B x T
  std::vector<uint8_t> valid;        ///< B x T
  std::vector<double> cost;          ///< B
  std::vector<int> completed;        ///< B
};

/// Flies every problem with `network`: sampled (temperature 1, stream (seed, b)) when
/// `sample`, else greedy. Records the decisions when `record`. Parallel over `threads`.
/// `embeddings` (B x (N+1) x D, optional) replaces the network's own encoder.
RolloutBatch Rollout(const infer::Network& network, const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                     bool sample, uint64_t seed, int threads, bool record, const float* embeddings = nullptr);

}  // namespace mrta::train
