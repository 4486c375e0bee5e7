// The metrics stream of a training run: one JSON line per step and per epoch, written
// to DIR/metrics.jsonl (docs/training.md#metrics).
#pragma once

#include <string>

namespace mrta::train {

/// One line of the metrics stream (also written to DIR/metrics.jsonl as JSON).
struct Metric {
  std::string json;
};

}  // namespace mrta::train
