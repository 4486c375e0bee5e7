// The teacher-forced pass of dynamic missions (docs/training.md#dynamic-missions): a
// mission's decisions were made on the encodings of the known sets it went through, so
// the pass encodes each (mission, known set) as the Eigen network did (infer's
// EncodeKnown) and takes each decision's log-probability on its own set's encoding.
// No torch types: the trainer turns these arrays into tensors.
#pragma once

#include "mrta/infer/config.h"
#include "rollout.h"

namespace mrta::train {

/// The encoder's inputs of every (mission, known set) of a dynamic rollout, mission-major
/// (row b * knownSets + g): the mission's node features, and for CAM each task's
/// neighbours among the set's known tasks, as EncodeKnown finds them in the scenario of
/// the known tasks (an unknown task's row names the depot: its embedding is masked out).
/// Throws std::invalid_argument where a known set has too few tasks for the network's
/// neighbourhood (CAM's k shrinks below model.neighbours there).
EncoderInputs KnownSetInputs(const infer::ModelConfig& config, const ProblemList& problems, const RolloutBatch& r);

/// The recorded decisions of known set `set` of every mission: a batch of the same B
/// missions (their costs and counts copied), each holding, in order, its decisions on
/// that set, padded to the longest such list (padded steps: valid 0, the depot feasible).
RolloutBatch KnownSetDecisions(const RolloutBatch& r, int set);

}  // namespace mrta::train
