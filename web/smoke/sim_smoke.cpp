// Flies whole missions with classical policies on generated scenarios and prints one
// line per mission: the outcome (exact, %.17g) and an FNV-1a hash of the decisions.
// Built natively and for WebAssembly; the outputs must be identical.
#include <cstdint>
#include <cstdio>
#include <memory>

#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"

namespace {

uint64_t Hash(const std::vector<mrta::sim::Decision>& decisions) {
  uint64_t h = 1469598103934665603ull;
  for (const auto& d : decisions) {
    for (int v : {d.robot, d.node}) {
      h ^= static_cast<uint64_t>(static_cast<uint32_t>(v));
      h *= 1099511628211ull;
    }
  }
  return h;
}

}  // namespace

int main() {
  using namespace mrta::sim;
  for (const char* generator : {"authors", "paper", "flood"}) {
    GeneratorSpec spec;
    spec.generator = generator;
    spec.count = 3;
    std::vector<Scenario> scenarios = Generate(spec);
    for (const char* policyName : {"random", "feas-rnd", "edf", "nearest", "slack"}) {
      std::unique_ptr<Policy> policy = MakeClassicalPolicy(policyName);
      for (int i = 0; i < spec.count; ++i) {
        for (RuleSet rules : {RuleSet::kPaper, RuleSet::kAuthorsCode}) {
          Mission mission(std::make_shared<const Problem>(scenarios[i], rules));
          Rng rng = Rng::ForStream(7, static_cast<uint64_t>(i));
          const Outcome o = FlyMission(mission, *policy, rng);
          std::printf("%s %d %s %s completed=%d distance=%.17g cost=%.17g decisions=%d hash=%016llx\n",
                      generator, i, policyName, RuleSetName(rules), o.completed, o.distanceKm,
                      o.cost, o.decisions, static_cast<unsigned long long>(Hash(mission.Decisions())));
        }
      }
    }
  }
  return 0;
}
