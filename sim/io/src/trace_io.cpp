#include "mrta/io/trace_io.h"

#include <nlohmann/json.hpp>

#include "json_fields.h"
#include "mrta/sim/scenario.h"

namespace mrta::io {

std::string TraceToJson(const TraceRecord& t) {
  nlohmann::ordered_json j;
  j["scenario"] = t.scenario;
  j["name"] = t.name.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(t.name);
  j["policy"] = t.policy;
  j["rules"] = t.rules;
  if (t.robots > 0) j["robots"] = t.robots;
  nlohmann::ordered_json d = nlohmann::ordered_json::array();
  for (const auto& [robot, node] : t.decisions) d.push_back({robot, node});
  j["decisions"] = std::move(d);
  j["completed"] = t.completed;
  j["distance"] = t.distanceKm;
  j["cost"] = t.cost;
  // A policy spec holds a file path, which need not be UTF-8: U+FFFD for each bad byte.
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::vector<TraceRecord> LoadTrace(const std::string& path) {
  const std::string text = ReadFile(path, "trace");
  std::vector<TraceRecord> out;
  ForEachJsonLine(text, [&](int line, const std::string& row) {
    const FieldReader r{path + ":" + std::to_string(line)};
    const nlohmann::json j = r.Parse(row);
    if (!j.is_object()) r.Fail("", "a trace line must be a JSON object, got " + TypeName(j));
    TraceRecord t;
    t.scenario = r.Int(r.Require(j, "scenario", "scenario"), "scenario");
    if (j.contains("name") && !j["name"].is_null()) t.name = r.String(j["name"], "name");
    if (j.contains("policy")) t.policy = r.String(j["policy"], "policy");
    if (j.contains("rules")) t.rules = r.String(j["rules"], "rules");
    if (j.contains("robots")) {
      t.robots = r.Int(j["robots"], "robots");
      if (t.robots < 1 || t.robots > sim::kMaxRobots) {
        r.Fail("robots", "must be in 1.." + std::to_string(sim::kMaxRobots) + ", got " + std::to_string(t.robots));
      }
    }
    const nlohmann::json& d = r.Require(j, "decisions", "decisions");
    if (!d.is_array()) r.Fail("decisions", "must be an array of [robot, node] pairs");
    t.decisions.reserve(d.size());
    for (size_t i = 0; i < d.size(); ++i) {
      const std::string at = "decisions[" + std::to_string(i) + "]";
      if (!d[i].is_array() || d[i].size() != 2) r.Fail(at, "must be a pair [robot, node]");
      t.decisions.emplace_back(r.Int(d[i][0], at + "[0]"), r.Int(d[i][1], at + "[1]"));
    }
    t.completed = r.Int(r.Require(j, "completed", "completed"), "completed");
    t.distanceKm = r.Number(r.Require(j, "distance", "distance"), "distance");
    t.cost = r.Number(r.Require(j, "cost", "cost"), "cost");
    out.push_back(std::move(t));
  });
  if (out.empty()) throw InputError(path + ": no trace lines (the file is empty)");
  return out;
}

}  // namespace mrta::io
