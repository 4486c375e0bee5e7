// Generators: the authors' test sets bit for bit, determinism, and the flood distribution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "../test_support.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/generators.h"

namespace mrta::sim {
namespace {

GeneratorSpec Spec(const std::string& generator, int tasks, int count, uint64_t seed = 1234) {
  GeneratorSpec s;
  s.generator = generator;
  s.tasks = tasks;
  s.count = count;
  s.seed = seed;
  return s;
}

class AuthorsSets : public ::testing::TestWithParam<int> {};

TEST_P(AuthorsSets, RecreatedBitForBit) {
  const int n = GetParam();
  MRTA_REQUIRE_SHARED(path, "data/authors/tasks" + std::to_string(n) + ".jsonl");
  const std::vector<Scenario> generated = Generate(Spec("authors", n, 100));
  const std::string text = io::ReadFile(path);
  const io::ScenarioFile file = io::LoadScenarios(path);
  ASSERT_EQ(file.scenarios.size(), generated.size());
  size_t start = 0;
  for (size_t s = 0; s < generated.size(); ++s) {
    const Scenario& a = generated[s];
    const Scenario& b = file.scenarios[s];
    ASSERT_EQ(a.name, b.name);
    ASSERT_EQ(a.depotX, b.depotX) << "scenario " << s;
    ASSERT_EQ(a.depotY, b.depotY) << "scenario " << s;
    ASSERT_EQ(a.tasks.size(), b.tasks.size());
    for (size_t k = 0; k < a.tasks.size(); ++k) {
      ASSERT_EQ(a.tasks[k].x, b.tasks[k].x) << "scenario " << s << " task " << k;
      ASSERT_EQ(a.tasks[k].y, b.tasks[k].y) << "scenario " << s << " task " << k;
      ASSERT_EQ(a.tasks[k].deadlineH, b.tasks[k].deadlineH) << "scenario " << s << " task " << k;
    }
    // And the text: our writer reproduces each line byte for byte.
    const size_t end = text.find('\n', start);
    ASSERT_EQ(io::ScenarioToJson(a), text.substr(start, end - start)) << "line " << s + 1;
    start = end + 1;
  }
}

INSTANTIATE_TEST_SUITE_P(Generators, AuthorsSets, ::testing::Values(50, 100, 200, 500));

TEST(Generators, AuthorsDefaultsMatchTheTestSets) {
  const std::vector<Scenario> g = Generate(Spec("authors", 50, 2));
  EXPECT_EQ(g[0].name, "authors-50-000");
  EXPECT_EQ(g[0].fleet.robots, 20);
  EXPECT_EQ(g[0].fleet.rangeKm, 4.0);
  EXPECT_EQ(g[0].fleet.capacity, 10);
  EXPECT_EQ(g[0].fleet.speedKmh, 10.0);
  // numpy: np.random.seed(1234); np.random.rand() == 0.1915194503788923
  EXPECT_EQ(g[0].depotX, 0.1915194503788923);
}

TEST(Generators, PaperIsDeterministicPerScenario) {
  const auto a = Generate(Spec("paper", 30, 5, 7));
  const auto b = Generate(Spec("paper", 30, 2, 7));
  const auto c = Generate(Spec("paper", 30, 2, 8));
  EXPECT_EQ(io::ScenarioToJson(a[1]), io::ScenarioToJson(b[1]));
  EXPECT_NE(io::ScenarioToJson(a[1]), io::ScenarioToJson(c[1]));
  for (const Scenario& s : a) {
    EXPECT_FALSE(HasErrors(Validate(s)));
    for (const Task& t : s.tasks) {
      EXPECT_GE(t.deadlineH, 0.1);
      EXPECT_LT(t.deadlineH, 1.0);
    }
  }
}

TEST(Generators, ScaleToTheAreaAndFleet) {
  GeneratorSpec spec = Spec("paper", 50, 3);
  spec.widthKm = 2.0;
  spec.heightKm = 0.5;
  spec.fleet.robots = 7;
  bool wide = false;
  for (const Scenario& s : Generate(spec)) {
    EXPECT_EQ(s.fleet.robots, 7);
    EXPECT_FALSE(HasErrors(Validate(s)));
    for (const Task& t : s.tasks) wide |= t.x > 1.0;
  }
  EXPECT_TRUE(wide);
}

double MeanNearestNeighbourKm(const Scenario& s) {
  double sum = 0;
  for (size_t i = 0; i < s.tasks.size(); ++i) {
    double best = 1e9;
    for (size_t j = 0; j < s.tasks.size(); ++j) {
      if (i == j) continue;
      best = std::min(best, std::hypot(s.tasks[i].x - s.tasks[j].x, s.tasks[i].y - s.tasks[j].y));
    }
    sum += best;
  }
  return sum / s.tasks.size();
}

TEST(Generators, FloodIsClusteredValidAndServable) {
  const auto flood = Generate(Spec("flood", 200, 10, 3));
  const auto paper = Generate(Spec("paper", 200, 10, 3));
  double floodNn = 0, paperNn = 0;
  for (size_t i = 0; i < flood.size(); ++i) {
    const std::vector<ScenarioIssue> issues = Validate(flood[i]);
    EXPECT_TRUE(issues.empty()) << flood[i].name << ": " << issues[0].field << " " << issues[0].message;
    for (const Task& t : flood[i].tasks) {
      EXPECT_GE(t.deadlineH, 0.1);
      EXPECT_LT(t.deadlineH, 1.0);
    }
    floodNn += MeanNearestNeighbourKm(flood[i]);
    paperNn += MeanNearestNeighbourKm(paper[i]);
  }
  // Victims live in neighbourhoods: much closer to each other than uniform points.
  EXPECT_LT(floodNn, 0.7 * paperNn);
  EXPECT_EQ(io::ScenarioToJson(flood[4]), io::ScenarioToJson(Generate(Spec("flood", 200, 5, 3))[4]));
}

double DistanceToPolyline(const FloodGeography& g, double x, double y) {
  double best = 1e300;
  for (size_t i = 0; i + 1 < g.riverX.size(); ++i) {
    const double ax = g.riverX[i], ay = g.riverY[i], bx = g.riverX[i + 1] - ax, by = g.riverY[i + 1] - ay;
    const double u = std::clamp(((x - ax) * bx + (y - ay) * by) / (bx * bx + by * by), 0.0, 1.0);
    best = std::min(best, std::hypot(x - ax - u * bx, y - ay - u * by));
  }
  return best;
}

TEST(Generators, FloodRiverIsTheOneTheVictimsLiveBy) {
  const GeneratorSpec spec = Spec("flood", 200, 4, 11);
  const auto flood = Generate(spec);
  for (int s = 0; s < 4; ++s) {
    const FloodGeography g = FloodRiver(spec, s);
    ASSERT_EQ(g.riverX.size(), g.riverY.size());
    ASSERT_GE(g.riverX.size(), 2u);
    // Scattered victims lie on the plain and neighbourhoods start on it: nearly all
    // victims are within the plain (plus a cluster's spread) of the river.
    int near = 0;
    for (const Task& t : flood[s].tasks) near += DistanceToPolyline(g, t.x, t.y) <= g.plainKm + 0.1;
    EXPECT_GE(near, 190) << flood[s].name;
    // The depot stands on dry ground beyond the plain.
    EXPECT_GT(DistanceToPolyline(g, flood[s].depotX, flood[s].depotY), g.plainKm) << flood[s].name;
    std::string gen;
    int tasks = 0, index = 0;
    uint64_t seed = 0;
    ASSERT_TRUE(ParseGeneratedName(flood[s].name, &gen, &tasks, &seed, &index)) << flood[s].name;
    EXPECT_EQ(gen, "flood");
    EXPECT_EQ(tasks, 200);
    EXPECT_EQ(seed, 11u);
    EXPECT_EQ(index, s);
  }
  std::string gen;
  int tasks = 0, index = 0;
  uint64_t seed = 0;
  ASSERT_TRUE(ParseGeneratedName("authors-50-007", &gen, &tasks, &seed, &index));
  EXPECT_EQ(seed, 1234u);
  EXPECT_EQ(index, 7);
  EXPECT_FALSE(ParseGeneratedName("my scenario", &gen, &tasks, &seed, &index));
  EXPECT_FALSE(ParseGeneratedName("flood-200-s7-003x", &gen, &tasks, &seed, &index));
  EXPECT_FALSE(ParseGeneratedName("lake-200-s7-003", &gen, &tasks, &seed, &index));
}

TEST(Generators, RejectBadSpecs) {
  EXPECT_THROW(Generate(Spec("nope", 10, 1)), std::invalid_argument);
  EXPECT_THROW(Generate(Spec("paper", 0, 1)), std::invalid_argument);
  EXPECT_THROW(Generate(Spec("paper", 10, 0)), std::invalid_argument);
}

// Every option checked as a scenario's field before anything is generated: `gen -g
// flood --width nan` (and any width from about 1e155) used to loop for ever, NaN ranges
// and speeds were written as null.
TEST(Generators, CheckEveryOptionLikeAScenarioField) {
  const double nan = std::nan("");
  struct Case {
    std::function<void(GeneratorSpec*)> set;
    std::string problem;
  };
  const Case cases[] = {
      {[&](GeneratorSpec* s) { s->widthKm = nan; }, "width: must be a finite number, got nan"},
      {[&](GeneratorSpec* s) { s->widthKm = 1e155; }, "width: must be at most 1e+06 km, got 1e+155"},
      {[&](GeneratorSpec* s) { s->heightKm = -1; }, "height: must be > 0, got -1"},
      {[&](GeneratorSpec* s) { s->fleet.rangeKm = nan; }, "range: must be a finite number, got nan"},
      {[&](GeneratorSpec* s) { s->fleet.speedKmh = std::numeric_limits<double>::infinity(); },
       "speed: must be a finite number, got inf"},
      {[&](GeneratorSpec* s) { s->fleet.robots = 0; }, "robots: must be >= 1, got 0"},
      {[&](GeneratorSpec* s) { s->fleet.capacity = -3; }, "capacity: must be >= 1, got -3"},
      {[&](GeneratorSpec* s) { s->tasks = kMaxTasks + 1; }, "tasks: must be in 1..100000, got 100001"},
      {[&](GeneratorSpec* s) { s->tasks = 100000, s->count = 501; },
       "count: tasks x count is at most 5e7 per set (100000 x 501); generate several sets"},
      {[&](GeneratorSpec* s) { s->dynamic.knownShare = nan; },
       "known: the share of victims known at the start must be in [0, 1], got nan"},
      {[&](GeneratorSpec* s) { s->dynamic.lossesPerMission = -1; }, "losses: the UAVs lost per mission must be in [0, 1e6], got -1"},
      {[&](GeneratorSpec* s) { s->generator = "authors", s->seed = 1ull << 32; },
       "seed: the authors generator takes numpy's 32-bit seed (< 2^32), got 4294967296"},
  };
  for (const char* generator : {"paper", "authors", "flood"}) {
    for (const Case& c : cases) {
      GeneratorSpec spec = Spec(generator, 10, 2);
      c.set(&spec);
      EXPECT_EQ(CheckGeneratorSpec(spec), c.problem) << generator;
      try {
        Generate(spec);
        ADD_FAILURE() << generator << ": " << c.problem << " was generated";
      } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()), c.problem);
      }
    }
  }
  // At the edges of the format: a tiny area and the largest one give valid scenarios.
  for (double side : {1e-9, 1e6}) {
    GeneratorSpec spec = Spec("flood", 50, 2);
    spec.widthKm = side;
    spec.heightKm = side;
    for (const Scenario& s : Generate(spec)) EXPECT_FALSE(HasErrors(Validate(s))) << side;
  }
}

}  // namespace
}  // namespace mrta::sim
