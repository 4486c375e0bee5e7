// The trainer's state (trainer.cpp: the steps, epochs and checkpoints; trainer_dist.cpp:
// the data-parallel parts). Private to mrta_train.
#pragma once

#include <torch/torch.h>

#include <atomic>
#include <exception>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <string>

#include "baselines.h"
#include "communicator.h"
#include "mrta/train/run_lock.h"
#include "mrta/train/trainer.h"
#include "nets.h"
#include "rollout.h"
#include "selection.h"

namespace mrta::train {

struct Trainer::Impl {
  TrainConfig cfg;
  std::string dir;
  std::unique_ptr<RunLock> lock;  // rank 0's claim on `dir`, for the run's life
  /// Data-parallel runs: the link to the other ranks (ProcessCommunicator; not owned);
  /// null for one process, whose path is exactly the single-process trainer's.
  Communicator* comm = nullptr;
  int localRanks = 1;  // ranks on this machine (their share of the cores)
  PolicyNet net{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer;
  std::unique_ptr<Baseline> baseline;
  std::unique_ptr<Selection> selection;
  /// Imitation teachers (imitate=, imitate_others=), made once: a network teacher reads its file.
  std::unique_ptr<Teacher> teacher, othersTeacher;
  int epoch = 0, batchInEpoch = 0;
  bool stepLearned = false;  // accumulate: a batch of the current optimiser step has gradients
  int64_t step = 0;
  double bestValidation = std::numeric_limits<double>::infinity();
  // The best selection key so far, lower is better: the mean selection cost, or with
  // selection_rule=win minus the smallest win probability.
  double bestSelection = std::numeric_limits<double>::infinity();
  // Timing of the current epoch (seconds), for the epoch metric and BenchEpoch.
  double tSample = 0, tBaseline = 0, tForwardBackward = 0, tOptimizer = 0, tBaselineTest = 0, tCommunication = 0;

  bool resumeNewSelection = false;  // Resume: a selection set given now starts its own record
  int Threads() const { return comm && cfg.threads == 0 ? std::max(1, ThreadsOf(cfg) / localRanks) : ThreadsOf(cfg); }
  int Rank() const { return comm ? comm->Rank() : 0; }
  int World() const { return comm ? comm->WorldSize() : 1; }
  /// Rank 0 alone writes the run directory.
  bool Writer() const { return Rank() == 0; }
  void Join(const TrainConfig& c);
  void Agree(std::exception_ptr failure) const;
  void ShareState();
  bool StopAsked(const std::atomic<bool>* stop) const;
  void CheckSameWeights(const infer::WeightFile& weights) const;
  void AllReduceGradients();
  /// The current weights, with the task counts and fleet sizes they are trained on.
  infer::WeightFile Weights() {
    infer::WeightFile w = net->ToWeights();
    w.trained = {cfg.tasksMin, cfg.tasksMax, cfg.robotsMin, cfg.robotsMax};
    return w;
  }
  /// This epoch's learning rate (TrainConfig::LearningRateAt).
  double LearningRate() const { return cfg.LearningRateAt(epoch); }
  void SetLearningRates();
  void Setup();
  void Step(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric);
  void EndEpoch(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric);
  std::string StateBytes() const;
  void Save() const;
  void Load(const std::string& bytes);
  void Emit(std::ofstream& metrics, const std::function<void(const Metric&)>& onMetric, const Metric& metric) {
    if (!Writer()) return;
    metrics << metric.json << "\n";
    metrics.flush();
    if (onMetric) onMetric(metric);
  }
};

}  // namespace mrta::train
