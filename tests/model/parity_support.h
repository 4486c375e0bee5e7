// Helpers of the parity suites (test_parity, test_parity_batched): rollout options,
// sharpened weights, single-mission tensors.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>

#include "mrta/infer/blas.h"
#include "mrta/infer/features.h"
#include "mrta/infer/network.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/policy.h"
#include "mrta/sim/rng.h"
#include "mrta/train/init.h"
#include "nets.h"
#include "rollout.h"

namespace mrta {

using infer::ContextKind;
using infer::ModelKind;
using Record = train::RolloutOptions::Record;

/// A sampled rollout's options: stream `seed`, `threads`, what it records, a teacher.
inline train::RolloutOptions Sampled(uint64_t seed, int threads, Record record = Record::kDecisions,
                              const train::Teacher* teacher = nullptr) {
  train::RolloutOptions o;
  o.decode = train::RolloutOptions::Decode::kSample;
  o.seed = seed;
  o.threads = threads;
  o.record = record;
  o.teacher = teacher;
  return o;
}

/// A greedy rollout on `threads`, recording nothing.
inline train::RolloutOptions Greedy(int threads) {
  train::RolloutOptions o;
  o.threads = threads;
  return o;
}

/// The width of a decoder's dynamic maps.
inline int DynamicColumns(infer::DynamicKind kind) { return infer::FeaturesOf(kind).Columns(); }

constexpr double kTolerance = 1e-4;

/// The shipped pooled CAM's architecture (cam-pooled.bin): timely actions, cover
/// features, a fleet code.
inline infer::ModelConfig ShippedPooledCam() {
  infer::ModelConfig config;
  config.kind = ModelKind::kCam;
  config.context = ContextKind::kPooled;
  config.robots = 0;
  config.dynamic = infer::DynamicKind::kCover;
  config.actions = infer::ActionKind::kTimely;
  config.fleet = infer::FleetCode::kHat;
  return config;
}



/// Random batch-norm statistics and gains, so that AM's normalisation is not the identity, and
/// decoder weights scaled up, so that the distributions are far from uniform (as a
/// trained policy's) and a mismatch cannot hide in near-equal probabilities.
inline void Sharpen(infer::WeightFile* w, uint64_t seed) {
  sim::Rng rng(seed);
  for (auto& [name, t] : w->tensors) {
    const bool mean = name.find("running_mean") != std::string::npos;
    const bool var = name.find("running_var") != std::string::npos;
    // Kool's uniform +-1/sqrt(D) makes the batch-norm gains tiny and every AM embedding
    // nearly the same; gains of order one keep the nodes apart.
    const bool gain = name.find(".bn") != std::string::npos && name.find(".weight") != std::string::npos;
    const float scale = name.rfind("dec.", 0) == 0 ? 2.0f : 1.0f;
    for (float& v : t.data) {
      if (mean) v = static_cast<float>(rng.Uniform(-0.5, 0.5));
      if (var) v = static_cast<float>(rng.Uniform(0.5, 2.0));
      if (gain) v = static_cast<float>(rng.Uniform(0.5, 1.5));
      if (!mean && !var && !gain) v *= scale;
    }
  }
}

inline torch::Tensor NodesTensor(const sim::Problem& p) {
  std::vector<float> f = infer::NodeFeatures(p);
  return torch::from_blob(f.data(), {1, p.NumNodes(), 3}, torch::kFloat32).clone();
}

inline torch::Tensor NeighboursTensor(const sim::Problem& p, int k) {
  const int ke = infer::EffectiveNeighbours(k, p.NumTasks());
  std::vector<int> nb = infer::Neighbours(p, k);
  std::vector<int64_t> wide(nb.begin(), nb.end());
  return torch::from_blob(wide.data(), {1, p.NumTasks(), ke}, torch::kInt64).clone();
}

inline train::DecisionBatch Decision(const sim::Mission& m, const infer::ModelConfig& c) {
  infer::DecisionFeatures f;
  infer::ComputeDecisionFeatures(m, c, &f);
  train::DecisionBatch d;
  d.current = torch::full({1, 1}, f.current, torch::kInt64);
  d.own = torch::from_blob(f.own, {1, 1, infer::kOwnFeatures}, torch::kFloat32).clone();
  d.robots = torch::from_blob(f.robots.data(), {1, 1, static_cast<int64_t>(f.robots.size())}, torch::kFloat32).clone();
  if (c.context == ContextKind::kPooled) {
    const int64_t others = static_cast<int64_t>(f.others.size() / infer::kOtherFeatures);
    d.others = torch::from_blob(f.others.data(), {1, 1, others, infer::kOtherFeatures}, torch::kFloat32).clone();
    d.othersMask = torch::ones({1, 1, others}, torch::kBool);
  }
  if (c.fleet == infer::FleetCode::kHat) d.fleet = train::FleetTensor(m.NumRobots(), 1, 1);
  std::vector<uint8_t> mask(m.Mask(), m.Mask() + m.problem().NumNodes());
  d.feasible = torch::from_blob(mask.data(), {1, 1, m.problem().NumNodes()}, torch::kUInt8).clone().to(torch::kBool);
  return d;
}


}  // namespace mrta
