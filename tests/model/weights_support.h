// Helpers of the weight-file and network suites (test_weights, test_untrusted): weights
// made without LibTorch and small problems.
#pragma once

#include <memory>
#include <string>

#include "mrta/infer/weights.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/mission.h"
#include "mrta/sim/rng.h"

namespace mrta::infer {

/// Random weights of an architecture (running variances positive), as a file would hold.
inline WeightFile RandomWeights(ModelKind kind, ContextKind context, int embed = 16, int heads = 2, uint64_t seed = 1,
                                DynamicKind dynamic = DynamicKind::kNone, FleetCode fleet = FleetCode::kNone) {
  WeightFile w;
  w.config.dynamic = dynamic;
  w.config.fleet = fleet;
  w.config.kind = kind;
  w.config.context = context;
  w.config.embed = embed;
  w.config.heads = heads;
  w.config.layers = 2;
  w.config.feedForward = 24;
  w.config.robots = context == ContextKind::kPaper ? 3 : 0;
  sim::Rng rng(seed);
  for (const TensorSpec& s : ArchitectureTensors(w.config)) {
    Tensor t;
    t.shape = s.shape;
    t.data.resize(static_cast<size_t>(t.Size()));
    const bool var = s.name.find("running_var") != std::string::npos;
    for (float& v : t.data) v = static_cast<float>(var ? rng.Uniform(0.5, 1.5) : rng.Uniform(-0.3, 0.3));
    w.tensors[s.name] = std::move(t);
  }
  return w;
}

/// A paper-distribution problem of `tasks` tasks flown by `robots` UAVs.
inline std::shared_ptr<const sim::Problem> SmallProblem(int tasks, int robots) {
  sim::GeneratorSpec spec;
  spec.tasks = tasks;
  spec.count = 1;
  spec.fleet.robots = robots;
  return std::make_shared<const sim::Problem>(sim::Generate(spec)[0], sim::RuleSet::kPaper);
}

/// The WeightError message of parsing `bytes` as "w.bin" ("" if they parse).
inline std::string ErrorOf(const std::string& bytes) {
  try {
    WeightFile::Parse(bytes, "w.bin");
  } catch (const WeightError& e) {
    return e.what();
  }
  return "";
}

}  // namespace mrta::infer
