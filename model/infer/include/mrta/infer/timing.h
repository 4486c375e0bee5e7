// Inference timing shared by `mrta bench infer` and its WebAssembly twin, so both
// measure exactly the same thing.
#pragma once

#include <memory>
#include <vector>

#include "mrta/infer/network.h"

namespace mrta::infer {

/// Single-thread medians over repeats, in microseconds.
struct InferTiming {
  double encodeUs = 0.0;    ///< Encode() of one mission
  double decisionUs = 0.0;  ///< LogProbs() + greedy choice, per decision
  double missionUs = 0.0;   ///< a whole greedy mission (encode + every decision + stepping)
  double decisions = 0.0;   ///< decisions per mission
};

/// Times greedy missions of `network` on `problems` (each repeat flies all of them).
InferTiming TimeInference(const Network& network, const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                          int repeats);

}  // namespace mrta::infer
