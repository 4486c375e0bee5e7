// Decision traces: one JSON line per scenario, as written by `mrta eval --trace`.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace mrta::io {

/// {"scenario": i, "name": ..., "policy": ..., "rules": ..., "decisions": [[robot, node], ...],
///  "robots": R, "completed": n, "distance": km, "cost": J}; nodes: 0 = depot, 1..N = tasks
/// in file order. "robots" (the fleet size flown, which --robots may override) is optional.
struct TraceRecord {
  int scenario = 0;
  std::string name;
  std::string policy;
  std::string rules;
  int robots = 0;  ///< fleet size flown (0 = not recorded: the scenario's own)
  std::vector<std::pair<int, int>> decisions;
  int completed = 0;
  double distanceKm = 0.0;
  double cost = 0.0;
};

/// One JSON line (no trailing newline).
std::string TraceToJson(const TraceRecord& record);

/// Reads a trace file; throws InputError naming file, line and field.
std::vector<TraceRecord> LoadTrace(const std::string& path);

}  // namespace mrta::io
