// The selection set of a run (selection=, selection_reference=, selection_rule=,
// docs/training.md#selection): scenario files flown greedily after every epoch, which
// decide policy-best.bin instead of the validation set.
#pragma once

#include <optional>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/train/config.h"
#include "mrta/train/metrics.h"
#include "communicator.h"
#include "rollout.h"

namespace mrta::train {

class Selection {
 public:
  /// Reads the entries' files and flies the reference policy on them once. Throws
  /// std::invalid_argument naming the file and the problem.
  /// With `comm`, Evaluate shares each entry's missions among the ranks.
  Selection(const TrainConfig& config, int threads, Communicator* comm = nullptr);

  bool Empty() const { return m_sets.empty(); }
  /// Flies `network` on every entry and fills m's selection fields. Returns the epoch's
  /// ranking key (lower is better: the mean cost, or minus the weakest win with
  /// selection_rule=win) when the epoch qualifies (with a reference: it beats it on every
  /// entry, a lower mean cost and no fewer complete missions), else nullopt.
  std::optional<double> Evaluate(const infer::Network& network, EpochMetrics* m) const;

 private:
  const TrainConfig& m_cfg;
  int m_threads;
  Communicator* m_comm;
  std::vector<std::vector<ProblemList>> m_sets;  // per entry, batch-sized parts
  // The reference: per entry its mean cost, complete missions and mission costs.
  std::vector<double> m_referenceCost;
  std::vector<int> m_referenceMissions;
  std::vector<std::vector<double>> m_referenceCosts;
};

}  // namespace mrta::train
