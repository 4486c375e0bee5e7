// The training library of a binary that links mrta_train (library.h).
#include "mrta/train/library.h"

#include "mrta/train/init.h"
#include "mrta/train/trainer.h"

namespace mrta::train {

namespace {

class Linked final : public TrainingLibrary {
 public:
  std::unique_ptr<TrainingRun> NewRun(const TrainConfig& config, const std::string& dir) const override {
    return std::make_unique<Trainer>(config, dir);
  }
  std::unique_ptr<TrainingRun> ResumeRun(const std::string& dir, const std::string& overrides) const override {
    return Trainer::Resume(dir, overrides);
  }
  infer::WeightFile RandomWeights(const infer::ModelConfig& config, uint64_t seed) const override {
    return InitialWeights(config, seed);
  }
  std::string BenchEpoch(const TrainConfig& config) const override { return train::BenchEpoch(config); }
  std::string BenchPass(const TrainConfig& config, int decisions, int repeats) const override {
    return train::BenchPass(config, decisions, repeats);
  }
};

}  // namespace

const TrainingLibrary& LinkedTrainingLibrary() {
  static const Linked library;
  return library;
}

}  // namespace mrta::train
