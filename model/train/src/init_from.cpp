// Fine-tuning's start (init_from.h).
#include "init_from.h"

#include <algorithm>
#include <stdexcept>

#include "mrta/infer/features.h"

namespace mrta::train {

infer::WeightFile InitialWeights(const TrainConfig& config, const infer::WeightFile& random) {
  const infer::WeightFile from = infer::WeightFile::Read(config.init);
  infer::ModelConfig same = from.config;
  same.actions = config.model.actions;
  same.dynamic = config.model.dynamic;
  // A fleet code may be gained (its map starts at zero), never lost.
  const bool gainsFleet = from.config.fleet == infer::FleetCode::kNone && config.model.fleet != infer::FleetCode::kNone;
  if (gainsFleet) same.fleet = config.model.fleet;
  // A paper context (one fleet size) may become a pooled one (any fleet size), not back.
  const bool toPooled =
      from.config.context == infer::ContextKind::kPaper && config.model.context == infer::ContextKind::kPooled;
  if (toPooled) {
    same.context = config.model.context;
    same.robots = config.model.robots;
  }
  // Dynamic features may be gained, never lost.
  if (same.ToText() != config.model.ToText() ||
      infer::FeaturesOf(from.config.dynamic).Columns() > infer::FeaturesOf(config.model.dynamic).Columns()) {
    throw std::invalid_argument("train config: init=" + config.init + " has another architecture:\n" +
                                from.config.ToText() + "the run's model.* is:\n" + config.model.ToText());
  }
  // The dynamic maps gain their new columns and a gained fleet code its map at zero
  // (infer::WidenDynamic), so that only a paper context becoming pooled still differs
  // from the run's architecture. (A paper context has no fleet code: toPooled widens the
  // context below, and its fleet map starts at zero here.)
  const infer::WeightFile wide = infer::WidenDynamic(from, config.model.dynamic, toPooled ? from.config.fleet : same.fleet);
  infer::WeightFile w = random;
  for (auto& [name, tensor] : w.tensors) {
    const auto it = wide.tensors.find(name);
    if (it == wide.tensors.end() && name == "dec.fleet.weight") {
      std::fill(tensor.data.begin(), tensor.data.end(), 0.0f);  // paper -> pooled with a fleet code
      continue;
    }
    if (it == wide.tensors.end()) continue;  // toPooled: the other robots' map keeps its random start
    if (toPooled && name == "dec.ctx.weight") {
      // [D, own | h[current] | ...]: the own state and the current node's embedding kept;
      // the paper context's fixed-fleet columns dropped, the pooled ones at zero.
      const int64_t rows = tensor.shape[0], cols = tensor.shape[1], srcCols = it->second.shape[1];
      const int64_t keep = infer::kOwnFeatures + config.model.embed;
      std::fill(tensor.data.begin(), tensor.data.end(), 0.0f);
      for (int64_t r = 0; r < rows; ++r) {
        std::copy_n(it->second.data.begin() + r * srcCols, keep, tensor.data.begin() + r * cols);
      }
    } else {
      tensor = it->second;
    }
  }
  return w;
}

}  // namespace mrta::train
