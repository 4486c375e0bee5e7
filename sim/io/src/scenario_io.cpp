#include "mrta/io/scenario_io.h"


#include <nlohmann/json.hpp>

#include "json_fields.h"
#include "mrta/sim/files.h"
#include "json_write.h"

namespace mrta::io {

using nlohmann::json;
using sim::Scenario;

namespace {

const char* const kScenarioFields[] = {"name", "area", "depot", "fleet", "tasks", "losses"};
const char* const kFleetFields[] = {"robots", "range", "capacity", "speed"};
const char* const kTaskFields[] = {"x", "y", "deadline", "release"};
const char* const kLossFields[] = {"robot", "time"};

template <size_t N>
void WarnUnknown(const json& obj, const char* const (&known)[N], const std::string& prefix,
                 const std::string& where, std::vector<std::string>* warnings) {
  if (!warnings) return;
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok |= it.key() == k;
    if (!ok) warnings->push_back(where + ": " + prefix + it.key() + ": unknown field, ignored");
  }
}

void ReadPair(const FieldReader& r, const json& obj, const char* key, double* a, double* b) {
  const json& v = r.Require(obj, key, key);
  if (!v.is_array() || v.size() != 2) r.Fail(key, "must be an array of two numbers [x, y]");
  *a = r.Number(v[0], std::string(key) + "[0]");
  *b = r.Number(v[1], std::string(key) + "[1]");
}

}  // namespace

Scenario ParseScenario(const std::string& text, const std::string& where,
                       std::vector<std::string>* warnings) {
  const FieldReader r{where};
  const json doc = r.Parse(text);
  if (!doc.is_object()) r.Fail("", "a scenario must be a JSON object, got " + TypeName(doc));
  WarnUnknown(doc, kScenarioFields, "", where, warnings);

  Scenario s;
  if (doc.contains("name")) s.name = r.String(doc["name"], "name");
  ReadPair(r, doc, "area", &s.widthKm, &s.heightKm);
  ReadPair(r, doc, "depot", &s.depotX, &s.depotY);

  const json& fleet = r.Require(doc, "fleet", "fleet");
  if (!fleet.is_object()) r.Fail("fleet", "must be an object, got " + TypeName(fleet));
  WarnUnknown(fleet, kFleetFields, "fleet.", where, warnings);
  s.fleet.robots = r.Int(r.Require(fleet, "robots", "fleet.robots"), "fleet.robots");
  s.fleet.rangeKm = r.Number(r.Require(fleet, "range", "fleet.range"), "fleet.range");
  s.fleet.capacity = r.Int(r.Require(fleet, "capacity", "fleet.capacity"), "fleet.capacity");
  s.fleet.speedKmh = r.Number(r.Require(fleet, "speed", "fleet.speed"), "fleet.speed");

  const json& tasks = r.Require(doc, "tasks", "tasks");
  if (!tasks.is_array()) r.Fail("tasks", "must be an array, got " + TypeName(tasks));
  s.tasks.resize(tasks.size());
  for (size_t i = 0; i < tasks.size(); ++i) {
    const std::string at = "tasks[" + std::to_string(i) + "]";
    const json& t = tasks[i];
    if (!t.is_object()) r.Fail(at, "must be an object {x, y, deadline}, got " + TypeName(t));
    WarnUnknown(t, kTaskFields, at + ".", where, warnings);
    s.tasks[i].x = r.Number(r.Require(t, "x", at + ".x"), at + ".x");
    s.tasks[i].y = r.Number(r.Require(t, "y", at + ".y"), at + ".y");
    s.tasks[i].deadlineH = r.Number(r.Require(t, "deadline", at + ".deadline"), at + ".deadline");
    if (t.contains("release")) s.tasks[i].releaseH = r.Number(t["release"], at + ".release");
  }
  // Dynamic missions (docs/scenarios.md#dynamic): the robots lost, and when.
  if (doc.contains("losses")) {
    const json& losses = doc["losses"];
    if (!losses.is_array()) r.Fail("losses", "must be an array of {robot, time}, got " + TypeName(losses));
    for (size_t i = 0; i < losses.size(); ++i) {
      const std::string at = "losses[" + std::to_string(i) + "]";
      const json& l = losses[i];
      if (!l.is_object()) r.Fail(at, "must be an object {robot, time}, got " + TypeName(l));
      WarnUnknown(l, kLossFields, at + ".", where, warnings);
      sim::Loss loss;
      loss.robot = r.Int(r.Require(l, "robot", at + ".robot"), at + ".robot");
      loss.timeH = r.Number(r.Require(l, "time", at + ".time"), at + ".time");
      s.losses.push_back(loss);
    }
  }

  for (const sim::ScenarioIssue& issue : sim::Validate(s)) {
    if (issue.severity == sim::ScenarioIssue::Severity::kError) r.Fail(issue.field, issue.message);
    if (warnings) warnings->push_back(where + ": " + issue.field + ": " + issue.message);
  }
  return s;
}

bool IsJsonLines(const std::string& path) {
  auto ends = [&](const std::string& suffix) {
    return path.size() >= suffix.size() &&
           path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  return ends(".jsonl") || ends(".ndjson");
}

std::string ReadFile(const std::string& path) {
  try {
    return sim::ReadWholeFile(path);
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
}

ScenarioFile LoadScenarios(const std::string& path) {
  const std::string text = ReadFile(path);
  ScenarioFile out;
  if (!IsJsonLines(path)) {
    out.scenarios.push_back(ParseScenario(text, path, &out.warnings));
    return out;
  }
  ForEachJsonLine(text, [&](int line, const std::string& row) {
    out.scenarios.push_back(ParseScenario(row, path + ":" + std::to_string(line), &out.warnings));
  });
  if (out.scenarios.empty()) throw InputError(path + ": no scenarios (the file is empty)");
  return out;
}

std::string ScenarioToJson(const Scenario& s) {
  // Written by hand (not through nlohmann::json) for Python-identical number text.
  std::string out = "{";
  if (!s.name.empty()) out += "\"name\":" + json(s.name).dump() + ",";
  auto pair = [&](const char* key, double a, double b) {
    out += std::string("\"") + key + "\":[";
    AppendNumber(out, a);
    out += ',';
    AppendNumber(out, b);
    out += "],";
  };
  pair("area", s.widthKm, s.heightKm);
  pair("depot", s.depotX, s.depotY);
  out += "\"fleet\":{\"robots\":" + std::to_string(s.fleet.robots) + ",\"range\":";
  AppendNumber(out, s.fleet.rangeKm);
  out += ",\"capacity\":" + std::to_string(s.fleet.capacity) + ",\"speed\":";
  AppendNumber(out, s.fleet.speedKmh);
  out += "},\"tasks\":[";
  for (size_t i = 0; i < s.tasks.size(); ++i) {
    out += i ? ",{\"x\":" : "{\"x\":";
    AppendNumber(out, s.tasks[i].x);
    out += ",\"y\":";
    AppendNumber(out, s.tasks[i].y);
    out += ",\"deadline\":";
    AppendNumber(out, s.tasks[i].deadlineH);
    if (s.tasks[i].releaseH != 0.0) {
      out += ",\"release\":";
      AppendNumber(out, s.tasks[i].releaseH);
    }
    out += '}';
  }
  out += ']';
  if (!s.losses.empty()) {
    out += ",\"losses\":[";
    for (size_t i = 0; i < s.losses.size(); ++i) {
      out += (i ? ",{\"robot\":" : "{\"robot\":") + std::to_string(s.losses[i].robot) + ",\"time\":";
      AppendNumber(out, s.losses[i].timeH);
      out += '}';
    }
    out += ']';
  }
  out += '}';
  return out;
}

void SaveScenarios(const std::string& path, const std::vector<Scenario>& scenarios) {
  std::string content;
  if (IsJsonLines(path)) {
    for (const Scenario& s : scenarios) content += ScenarioToJson(s) + "\n";
  } else {
    if (scenarios.size() != 1) {
      throw std::invalid_argument(path + ": a .json file holds one scenario; use .jsonl for " +
                                  std::to_string(scenarios.size()));
    }
    content = ScenarioToJson(scenarios[0]) + "\n";
  }
  sim::WriteFileAtomic(path, content);
}

}  // namespace mrta::io
