// Flies one greedy mission of a weight file on the first authors' 200-task scenario and
// prints its trace ("robot node" per decision) and outcome. Built natively and for
// WebAssembly; the two traces must be identical.
// Usage: mrta_infer_smoke WEIGHTS [ROBOTS [sharpen]]
// "sharpen" sets batch-norm gains to order one and doubles the decoder's weights (as the
// parity test does): randomly initialised AM is otherwise nearly uniform, and a
// rounding-level difference between two builds could then break a near-tie.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "mrta/infer/policy.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"

int main(int argc, char** argv) {
  using namespace mrta;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s WEIGHTS [ROBOTS]\n", argv[0]);
    return 2;
  }
  try {
    infer::WeightFile weights = infer::WeightFile::Read(argv[1]);
    if (argc > 3 && std::string(argv[3]) == "sharpen") {
      sim::Rng rng(3);
      for (auto& [name, t] : weights.tensors) {
        const bool gain = name.find(".bn") != std::string::npos && name.find(".weight") != std::string::npos;
        for (float& v : t.data) {
          if (gain) v = static_cast<float>(rng.Uniform(0.5, 1.5));
          if (name.rfind("dec.", 0) == 0) v *= 2.0f;
        }
      }
    }
    auto network = std::make_shared<const infer::Network>(std::move(weights));
    sim::GeneratorSpec spec;
    spec.generator = "authors";
    spec.count = 1;
    if (argc > 2) spec.fleet.robots = std::atoi(argv[2]);
    sim::Mission mission(std::make_shared<const sim::Problem>(sim::Generate(spec)[0], sim::RuleSet::kPaper));
    auto policy = infer::MakeNetworkPolicy(network, {}, "greedy");
    sim::Rng rng(1);
    const sim::Outcome o = sim::FlyMission(mission, *policy, rng);
    for (const sim::Decision& d : mission.Decisions()) std::printf("%d %d\n", d.robot, d.node);
    std::printf("completed=%d decisions=%d distance=%.9f\n", o.completed, o.decisions, o.distanceKm);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
