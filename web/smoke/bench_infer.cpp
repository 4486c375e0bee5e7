// The WebAssembly twin of `mrta bench infer`: the same measurement (infer::TimeInference)
// on the same scenarios, for the weight file it is given. Prints one line:
// encode_us=... decision_us=... mission_us=... decisions=...
// Usage: mrta_bench_infer WEIGHTS REPEATS
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "mrta/infer/timing.h"
#include "mrta/sim/generators.h"

int main(int argc, char** argv) {
  using namespace mrta;
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s WEIGHTS REPEATS\n", argv[0]);
    return 2;
  }
  try {
    const auto network = infer::Network::Load(argv[1]);
    sim::GeneratorSpec spec;
    spec.generator = "authors";  // the same scenarios as `mrta bench infer`
    spec.tasks = 200;
    spec.fleet.robots = 20;
    spec.count = 10;
    std::vector<std::shared_ptr<const sim::Problem>> problems;
    for (sim::Scenario& s : sim::Generate(spec)) problems.push_back(std::make_shared<const sim::Problem>(std::move(s), sim::RuleSet::kPaper));
    const infer::InferTiming t = infer::TimeInference(*network, problems, std::atoi(argv[2]));
    std::printf("encode_us=%.3f decision_us=%.4f mission_us=%.3f decisions=%.2f\n", t.encodeUs, t.decisionUs,
                t.missionUs, t.decisions);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
