// Pieces shared by the subcommands: policy specs and dataset loading.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mrta/sim/mission.h"
#include "mrta/sim/policy.h"

namespace mrta::cli {

/// Builds a policy from a spec: a classical name (see ClassicalPolicyNames()).
/// Throws std::invalid_argument listing the valid specs.
std::unique_ptr<sim::Policy> MakePolicy(const std::string& spec);

/// Help text listing the policy specs.
std::string PolicyHelp();

/// Parses --rules; throws std::invalid_argument on anything but paper / authors-code.
sim::RuleSet ParseRules(const std::string& text);

/// A dataset ready to fly: the scenarios (with the --robots override applied) as Problems.
struct Dataset {
  std::vector<sim::Scenario> scenarios;
  std::vector<std::shared_ptr<const sim::Problem>> problems;
};

/// Loads a scenario file, applies `robots` (> 0 overrides every scenario's fleet size),
/// and prints the number of warnings (and the first few) to stderr.
Dataset LoadDataset(const std::string& path, int robots, sim::RuleSet rules);

}  // namespace mrta::cli
