// Scenario files: round trips and one clear error per kind of bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "mrta/io/scenario_io.h"
#include "mrta/sim/files.h"
#include "mrta/io/trace_io.h"
#include "mrta/sim/generators.h"

namespace mrta::io {
namespace {

const char* const kGood =
    R"({"name":"t","area":[1.0,1.0],"depot":[0.5,0.5],"fleet":{"robots":2,"range":4.0,"capacity":10,"speed":10.0},"tasks":[{"x":0.1,"y":0.2,"deadline":0.5},{"x":0.9,"y":0.8,"deadline":0.7}]})";

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/mrta_io_" + name;
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// The message of the InputError thrown for `json`, or "" if it parsed.
std::string ErrorOf(const std::string& json) {
  try {
    std::vector<std::string> warnings;
    ParseScenario(json, "f.json", &warnings);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(ScenarioIo, ParsesTheFormat) {
  std::vector<std::string> warnings;
  const sim::Scenario s = ParseScenario(kGood, "f.json", &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.fleet.robots, 2);
  EXPECT_EQ(s.fleet.capacity, 10);
  ASSERT_EQ(s.tasks.size(), 2u);
  EXPECT_EQ(s.tasks[1].deadlineH, 0.7);
  EXPECT_EQ(ScenarioToJson(s), kGood);
}

TEST(ScenarioIo, NameIsOptional) {
  const std::string noName = Replace(kGood, R"("name":"t",)", "");
  EXPECT_EQ(ErrorOf(noName), "");
}

struct BadCase {
  const char* from;
  const char* to;
  const char* expected;  // substring of the message
};

TEST(ScenarioIo, ClearErrorsNameFieldAndProblem) {
  const BadCase cases[] = {
      {R"("depot":[0.5,0.5],)", "", "f.json: depot: missing"},
      {R"("robots":2)", R"("robots":"2")", "fleet.robots: must be an integer, got a string"},
      {R"("robots":2)", R"("robots":2.5)", "fleet.robots: must be an integer"},
      {R"("robots":2)", R"("robots":0)", "fleet.robots: must be >= 1"},
      {R"("speed":10.0)", R"("speed":0)", "fleet.speed: must be > 0"},
      {R"("range":4.0)", R"("range":-1)", "fleet.range: must be > 0"},
      {R"("capacity":10)", R"("capacity":0)", "fleet.capacity: must be >= 1"},
      {R"("range":4.0)", R"("range":1e999)", "invalid JSON: number overflow parsing '1e999'"},
      {R"("deadline":0.5)", R"("deadline":NaN)", "invalid JSON"},
      {R"("deadline":0.5)", R"("deadline":0)", "tasks[0].deadline: must be > 0 hours"},
      {R"("deadline":0.7)", R"("deadline":null)", "tasks[1].deadline: must be a number, got null"},
      {R"("x":0.9)", R"("x":1.5)", "tasks[1]: (1.5, 0.8) lies outside the area"},
      {R"("depot":[0.5,0.5])", R"("depot":[-0.1,0.5])", "depot: (-0.1, 0.5) lies outside the area"},
      {R"("depot":[0.5,0.5])", R"("depot":[0.5])", "depot: must be an array of two numbers"},
      {R"("area":[1.0,1.0])", R"("area":[1.0,0])", "area[1]: must be > 0"},
      {R"({"x":0.1,"y":0.2,"deadline":0.5},{"x":0.9,"y":0.8,"deadline":0.7})", "", "tasks: a scenario needs at least one task"},
      {R"("tasks":[)", R"("tasks":{"a":1},"x":[)", "tasks: must be an array, got an object"},
      {R"("tasks":[)", R"("tasks":[[1],)", "tasks[0]: must be an object {x, y, deadline}, got an array"},
      {R"("fleet":{)", R"("fleet":[{)", "invalid JSON"},
  };
  for (const BadCase& c : cases) {
    const std::string msg = ErrorOf(Replace(kGood, c.from, c.to));
    EXPECT_NE(msg.find(c.expected), std::string::npos) << "got: " << msg << "\nexpected: " << c.expected;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  EXPECT_NE(ErrorOf("[1,2]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("invalid JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"name":"t","area":[1,1],"depot":[0.5,0.5],"fleet":3,"tasks":[]})").find("fleet: must be an object"),
            std::string::npos);
}

TEST(ScenarioIo, WarningsForUnknownFieldsAndUnservableTasks) {
  std::vector<std::string> warnings;
  std::string json = Replace(kGood, R"("name":"t",)", R"("name":"t","colour":"red",)");
  json = Replace(json, R"("range":4.0)", R"("range":0.9)");  // both tasks 0.5 km away: 1.0 > 0.9
  ParseScenario(json, "f.json", &warnings);
  ASSERT_EQ(warnings.size(), 3u);
  EXPECT_EQ(warnings[0], "f.json: colour: unknown field, ignored");
  EXPECT_NE(warnings[1].find("tasks[0]: round trip from the depot"), std::string::npos);
}

TEST(ScenarioIo, JsonLinesNameTheLine) {
  const std::string path = TempPath("lines.jsonl");
  const std::string bad = Replace(kGood, R"("deadline":0.7)", R"("deadline":-2)");
  Write(path, std::string(kGood) + "\n\n" + bad + "\n");
  try {
    LoadScenarios(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":3: tasks[1].deadline: must be > 0 hours, got -2");
  }
  Write(path, "\n \n");
  EXPECT_THROW(LoadScenarios(path), InputError);
  EXPECT_THROW(LoadScenarios(TempPath("does-not-exist.jsonl")), InputError);
}

TEST(ScenarioIo, SaveAndLoadRoundTripAtomically) {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.count = 3;
  spec.tasks = 40;
  const std::vector<sim::Scenario> scenarios = sim::Generate(spec);
  const std::string path = TempPath("round.jsonl");
  SaveScenarios(path, scenarios);
  const ScenarioFile back = LoadScenarios(path);
  ASSERT_EQ(back.scenarios.size(), 3u);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(ScenarioToJson(back.scenarios[i]), ScenarioToJson(scenarios[i]));
  const std::string one = TempPath("one.json");
  SaveScenarios(one, {scenarios[1]});
  EXPECT_EQ(ScenarioToJson(LoadScenarios(one).scenarios[0]), ScenarioToJson(scenarios[1]));
  EXPECT_THROW(SaveScenarios(one, scenarios), std::invalid_argument);
  EXPECT_EQ(ScenarioToJson(LoadScenarios(one).scenarios[0]), ScenarioToJson(scenarios[1]));  // untouched
  EXPECT_THROW(sim::WriteFileAtomic("/nonexistent-dir/x.json", "{}"), std::runtime_error);
}

TEST(TraceIo, RoundTripAndErrors) {
  TraceRecord t;
  t.scenario = 3;
  t.name = "n";
  t.policy = "edf";
  t.rules = "paper";
  t.robots = 10;
  t.decisions = {{0, 5}, {1, 0}};
  t.completed = 1;
  t.distanceKm = 1.25;
  t.cost = 0.5;
  const std::string path = TempPath("trace.jsonl");
  Write(path, TraceToJson(t) + "\n");
  const std::vector<TraceRecord> back = LoadTrace(path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].decisions, t.decisions);
  EXPECT_EQ(back[0].robots, 10);
  EXPECT_EQ(TraceToJson(back[0]), TraceToJson(t));
  Write(path, TraceToJson(t) + "\n" + R"({"scenario":1,"decisions":[[0]],"completed":0,"distance":0,"cost":1})" + "\n");
  try {
    LoadTrace(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2: decisions[0]: must be a pair [robot, node]");
  }
}

}  // namespace
}  // namespace mrta::io
