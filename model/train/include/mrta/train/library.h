// The LibTorch half of the project as one object, so that programs load it only for the
// commands that train: `mrta init`, `mrta train`, `mrta bench train|pass|infer` and the
// studio's training tab dlopen libmrta_train_plugin.so (about 0.7 s of LibTorch); every
// other command starts without it.
#pragma once

#include <memory>
#include <string>

#include "mrta/train/run.h"

namespace mrta::train {

/// What the LibTorch half provides. Thread-safe (its functions keep no state).
class TrainingLibrary {
 public:
  virtual ~TrainingLibrary() = default;
  /// A new run in `dir` (Trainer::Trainer) and an existing one continued (Trainer::Resume).
  virtual std::unique_ptr<TrainingRun> NewRun(const TrainConfig& config, const std::string& dir) const = 0;
  virtual std::unique_ptr<TrainingRun> ResumeRun(const std::string& dir, const std::string& overrides) const = 0;
  /// A randomly initialised policy (init.h).
  virtual infer::WeightFile RandomWeights(const infer::ModelConfig& config, uint64_t seed) const = 0;
  /// The trainer's benchmarks (trainer.h: BenchEpoch, BenchPass).
  virtual std::string BenchEpoch(const TrainConfig& config) const = 0;
  virtual std::string BenchPass(const TrainConfig& config, int decisions, int repeats) const = 0;
};

/// The library of this process: loaded on the first call (dlopen of
/// libmrta_train_plugin.so: $MRTA_TRAIN_PLUGIN if set, else beside the executable, else
/// in ../bin from it) and kept. Throws std::runtime_error saying what is missing
/// (e.g. a build without LibTorch). Thread-safe.
const TrainingLibrary& LoadTrainingLibrary();

/// True when the environment names this process a data-parallel rank other than 0
/// (torchrun's RANK, else Slurm's SLURM_PROCID; docs/training.md#many-machines): it writes
/// nothing to a run directory and prints no progress.
bool IsOtherRank();

/// Whether the library is loaded already (the studio shows LibTorch's state).
bool TrainingLibraryLoaded();

/// The library linked into this binary (mrta_train; the plugin and the tests).
const TrainingLibrary& LinkedTrainingLibrary();

}  // namespace mrta::train
