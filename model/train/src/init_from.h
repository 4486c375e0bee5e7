// Fine-tuning's start (training key init=): a weight file's tensors in the run's
// architecture.
#pragma once

#include "mrta/infer/weights.h"
#include "mrta/train/config.h"

namespace mrta::train {

/// The weights a run with `config.init` starts from: the file's tensors, in the layout of
/// `random` (the run's own random start, same architecture as config.model). The file
/// must have the run's architecture, except that its action set may differ (the run's
/// wins), dynamic features may be gained (none -> slack -> rivals -> last -> cover) and
/// a fleet code gained, their new map columns at zero, and a paper context may become a
/// pooled one (the encoder and node maps kept; the context map keeps its own-state and
/// current-node columns, its pooled columns at zero; the other robots' map keeps its
/// random start, which a ReLU of zeros would never move). A decoder so first decides
/// exactly as the file's policy. Throws std::invalid_argument for another architecture,
/// infer::WeightError for a bad file.
infer::WeightFile InitialWeights(const TrainConfig& config, const infer::WeightFile& random);

}  // namespace mrta::train
