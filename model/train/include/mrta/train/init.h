// Randomly initialised policies, built with the LibTorch networks. No torch types here.
#pragma once

#include <cstdint>

#include "mrta/infer/weights.h"

namespace mrta::train {

/// A policy with the given architecture, initialised as Kool et al. (every parameter
/// uniform in +-1/sqrt(last dimension)) from LibTorch's generator seeded with `seed`;
/// batch-norm statistics at their initial values (mean 0, variance 1).
infer::WeightFile InitialWeights(const infer::ModelConfig& config, uint64_t seed);

}  // namespace mrta::train
