// Reading and writing scenarios (JSON: one scenario; JSON Lines: a dataset, one scenario
// per line) and small file helpers. The format is documented in docs/scenarios.md.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "mrta/sim/scenario.h"

namespace mrta::io {

/// Bad input. what() is one line naming the file, the line (JSON Lines), the field and
/// the problem, e.g. "data.jsonl:3: tasks[7].deadline: must be > 0 hours, got -1".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Scenarios read from a file, with the warnings met on the way (same format as errors).
struct ScenarioFile {
  std::vector<sim::Scenario> scenarios;
  std::vector<std::string> warnings;
};

/// Reads a .jsonl/.ndjson dataset (blank lines skipped) or a .json file holding one
/// scenario. Throws InputError on the first error.
ScenarioFile LoadScenarios(const std::string& path);

/// Parses one scenario from JSON text. `where` prefixes messages ("file.jsonl:3").
/// Unknown fields and servability problems are appended to `warnings`.
sim::Scenario ParseScenario(const std::string& text, const std::string& where,
                            std::vector<std::string>* warnings);

/// One-line JSON of a scenario, fields in the order name, area, depot, fleet, tasks (a
/// task's release only when it is after the start), losses (only when there are any).
std::string ScenarioToJson(const sim::Scenario& scenario);

/// Writes scenarios atomically: JSON Lines for .jsonl/.ndjson, else a single scenario
/// (std::invalid_argument if there is not exactly one).
void SaveScenarios(const std::string& path, const std::vector<sim::Scenario>& scenarios);

/// True if `path` ends in .jsonl or .ndjson.
bool IsJsonLines(const std::string& path);

/// Reads a whole file; throws InputError("PATH: cannot open ...") on failure.
std::string ReadFile(const std::string& path);

}  // namespace mrta::io
