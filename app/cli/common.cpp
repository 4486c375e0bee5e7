#include "cli/common.h"

#include <cstdio>
#include <stdexcept>

#include "mrta/infer/policy.h"
#include "mrta/io/scenario_io.h"

namespace mrta::cli {

std::unique_ptr<sim::Policy> MakePolicy(const std::string& spec) {
  if (auto p = sim::MakeClassicalPolicy(spec)) return p;
  if (auto p = infer::MakeNetworkPolicyFromSpec(spec)) return p;
  if (auto p = infer::MakeClassicalSearchFromSpec(spec)) return p;
  throw std::invalid_argument("unknown policy '" + spec + "'; expected one of: " + PolicyHelp());
}

std::string PolicyHelp() {
  std::string out;
  for (const std::string& name : sim::ClassicalPolicyNames()) {
    out += (out.empty() ? "" : ", ") + name;
  }
  return out + ", " + infer::NetworkPolicyHelp();
}

sim::RuleSet ParseRules(const std::string& text) {
  sim::RuleSet rules;
  if (!sim::ParseRuleSet(text, &rules)) {
    throw std::invalid_argument("--rules must be paper or authors-code, got '" + text + "'");
  }
  return rules;
}

Dataset LoadDataset(const std::string& path, int robots, sim::RuleSet rules) {
  io::ScenarioFile file = io::LoadScenarios(path);
  constexpr size_t kShown = 3;
  for (size_t i = 0; i < file.warnings.size() && i < kShown; ++i) {
    std::fprintf(stderr, "mrta: warning: %s\n", file.warnings[i].c_str());
  }
  if (file.warnings.size() > kShown) {
    std::fprintf(stderr, "mrta: warning: ... and %zu more warnings\n", file.warnings.size() - kShown);
  }
  Dataset d;
  d.scenarios = std::move(file.scenarios);
  for (sim::Scenario& s : d.scenarios) {
    if (robots > 0) s.fleet.robots = robots;
    d.problems.push_back(std::make_shared<const sim::Problem>(s, rules));
  }
  return d;
}

}  // namespace mrta::cli
