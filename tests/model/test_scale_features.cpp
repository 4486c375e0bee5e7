// The encoder's and the decision's large-N shortcuts give exactly the definitions' results:
// Neighbours through a grid against a sort of all pairs, ties included; the cover and
// last-chance features from counts kept across decisions (RobotsInTime) against testing
// every robot at every task; a decision over the live columns kept across decisions against
// one over a fresh layout (docs/benchmarks.md#scale).
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mrta/infer/features.h"
#include "mrta/infer/network.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/policy.h"
#include "mrta/sim/rng.h"

namespace mrta::infer {
namespace {

/// The definition: per task the k smallest (squared distance, index) pairs of all others.
std::vector<int> NeighboursBySort(const sim::Problem& p, int k) {
  const int n = p.NumTasks(), ke = EffectiveNeighbours(k, n);
  std::vector<int> out;
  for (int i = 1; i <= n; ++i) {
    std::vector<std::pair<double, int>> all;
    for (int j = 1; j <= n; ++j) {
      if (j == i) continue;
      const double dx = p.X(i) - p.X(j), dy = p.Y(i) - p.Y(j);
      all.push_back({dx * dx + dy * dy, j});
    }
    std::sort(all.begin(), all.end());
    for (int m = 0; m < ke; ++m) out.push_back(all[m].second);
  }
  return out;
}

sim::Problem ProblemAt(const std::vector<std::pair<double, double>>& points, double width, double height) {
  sim::Scenario s;
  s.widthKm = width, s.heightKm = height;
  s.depotX = s.depotY = 0.0;
  for (const auto& [x, y] : points) s.tasks.push_back({x, y, 1.0});
  return sim::Problem(s, sim::RuleSet::kPaper);
}

TEST(ScaleFeatures, GridNeighboursEqualTheSortOfAllPairs) {
  sim::Rng rng(7);
  std::vector<std::vector<std::pair<double, double>>> cases;
  for (int n : {2, 3, 4, 6, 7, 50, 600, 3000}) {  // uniform
    std::vector<std::pair<double, double>> pts;
    for (int i = 0; i < n; ++i) pts.push_back({rng.Uniform(), rng.Uniform()});
    cases.push_back(pts);
  }
  {  // a lattice: many equal distances (ties to the lower index)
    std::vector<std::pair<double, double>> pts;
    for (int i = 0; i < 40; ++i) {
      for (int j = 0; j < 25; ++j) pts.push_back({i / 40.0, j / 40.0});
    }
    cases.push_back(pts);
  }
  {  // duplicates, a line (no height), and one far cluster
    std::vector<std::pair<double, double>> dup(30, {0.5, 0.5}), line, cluster;
    for (int i = 0; i < 30; ++i) dup.push_back({0.5, 0.5 + (i % 3) * 0.01});
    for (int i = 0; i < 200; ++i) line.push_back({rng.Uniform(), 0.25});
    for (int i = 0; i < 300; ++i) cluster.push_back({0.001 * rng.Uniform(), 0.001 * rng.Uniform()});
    cluster.push_back({0.999, 0.999});
    cases.push_back(dup), cases.push_back(line), cases.push_back(cluster);
    cases.push_back(std::vector<std::pair<double, double>>(12, {0.3, 0.7}));  // all one point
  }
  for (size_t c = 0; c < cases.size(); ++c) {
    const sim::Problem p = ProblemAt(cases[c], 1.0, 1.0);
    for (int k : {1, 5, 10}) {
      ASSERT_EQ(Neighbours(p, k), NeighboursBySort(p, k)) << "case " << c << ", k " << k;
    }
  }
}

/// Flies `scenario` with `policy`, comparing the features at every decision.
void ExpectSameFlagsAtEveryDecision(const sim::Scenario& scenario, const std::string& policy) {
  const auto problem = std::make_shared<const sim::Problem>(scenario, sim::RuleSet::kPaper);
  sim::Mission m(problem);
  const auto chooser = sim::MakeClassicalPolicy(policy);
  sim::Rng rng(3);
  RobotsInTime counts;
  const size_t nodes = static_cast<size_t>(problem->NumNodes());
  std::vector<float> cover(nodes), coverFast(nodes), last(nodes), lastFast(nodes), rival(nodes), rivalFast(nodes);
  const std::vector<uint8_t> every(nodes, 1);
  int decisions = 0;
  while (!m.Done()) {
    counts.Update(m);
    CoverFeatures(m, m.Mask(), cover.data());
    CoverFeatures(m, counts, m.Mask(), coverFast.data());
    LastChanceFeatures(m, m.Mask(), last.data());
    LastChanceFeatures(m, counts, m.Mask(), lastFast.data());
    ASSERT_EQ(cover, coverFast) << policy << ", decision " << decisions;
    ASSERT_EQ(last, lastFast) << policy << ", decision " << decisions;
    for (const uint8_t* mask : {m.Mask(), every.data()}) {  // every node too: rivals at infeasible tasks
      RivalFeatures(m, mask, rival.data());
      RivalFeatures(m, counts, mask, rivalFast.data());
      ASSERT_EQ(rival, rivalFast) << policy << ", decision " << decisions;
    }
    m.Step(chooser->Choose(m, rng));
    ++decisions;
  }
  EXPECT_GT(decisions, scenario.NumTasks() / 2);
}

TEST(ScaleFeatures, KeptCountsGiveTheCoverLastChanceAndRivalFlags) {
  for (const char* generator : {"paper", "flood"}) {
    sim::GeneratorSpec spec;
    spec.generator = generator;
    spec.tasks = 150;
    spec.count = 1;
    spec.fleet.robots = 12;
    for (const char* policy : {"edf", "random"}) ExpectSameFlagsAtEveryDecision(sim::Generate(spec)[0], policy);
  }
  // A dynamic flood mission: releases and losses.
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = 120;
  spec.count = 1;
  spec.fleet.robots = 8;
  spec.dynamic.knownShare = 0.5;
  spec.dynamic.lossesPerMission = 2.0;
  ExpectSameFlagsAtEveryDecision(sim::Generate(spec)[0], "edf");
}

/// The first scenario of `generator` (default seed) with `tasks` tasks and `robots` UAVs.
std::shared_ptr<const sim::Problem> GeneratedProblem(const char* generator, int tasks, int robots) {
  sim::GeneratorSpec spec;
  spec.generator = generator;
  spec.tasks = tasks;
  spec.count = 1;
  spec.fleet.robots = robots;
  return std::make_shared<const sim::Problem>(sim::Generate(spec)[0], sim::RuleSet::kPaper);
}

// Counts kept for one mission and then brought to another's state (a search jumps between
// rollouts): every robot may have moved, and the flags are still the definitions'.
TEST(ScaleFeatures, KeptCountsFollowJumpsBetweenMissions) {
  const auto problem = GeneratedProblem("paper", 120, 10);
  sim::Mission a(problem), b(problem);
  const auto edf = sim::MakeClassicalPolicy("edf"), random = sim::MakeClassicalPolicy("random");
  sim::Rng rng(11);
  RobotsInTime counts;
  const size_t nodes = static_cast<size_t>(problem->NumNodes());
  std::vector<float> rival(nodes), rivalFast(nodes), cover(nodes), coverFast(nodes);
  for (int step = 0; !a.Done() && !b.Done(); ++step) {
    sim::Mission& m = step % 3 == 0 ? b : a;  // a, a, b, a, a, b, ...
    counts.Update(m);
    RivalFeatures(m, m.Mask(), rival.data());
    RivalFeatures(m, counts, m.Mask(), rivalFast.data());
    CoverFeatures(m, m.Mask(), cover.data());
    CoverFeatures(m, counts, m.Mask(), coverFast.data());
    ASSERT_EQ(rival, rivalFast) << "step " << step;
    ASSERT_EQ(cover, coverFast) << "step " << step;
    m.Step((step % 3 == 0 ? random : edf)->Choose(m, rng));
  }
}

// The live columns of an encoding flown from the start (dead columns kept until an eighth
// of them has gone, then rebuilt) and those of a fresh encoding of the same state (every
// active task, nothing dead) give bit-identical log-probabilities: the sums run over the
// feasible nodes in node order, whatever the columns. Both paths run: the live columns
// (many feasible nodes) and the compact copy (few).
TEST(ScaleFeatures, DecisionsDoNotDependOnTheColumnLayout) {
  const auto network = Network::Load(std::string(MRTA_SOURCE_DIR) + "/assets/policies/cam-pooled.bin");
  const auto problem = GeneratedProblem("flood", 700, 12);
  sim::Mission m(problem);
  Encoding kept;
  network->Encode(*problem, &kept);
  std::vector<float> logp, fresh;
  int decisions = 0, few = 0, many = 0;
  while (!m.Done()) {
    network->LogProbs(m, &kept, &logp);
    const int feasible = static_cast<int>(m.FeasibleNodes().size());
    (feasible <= 64 ? few : many) += 1;
    if (decisions % 7 == 0) {
      Encoding other;
      network->Encode(*problem, &other);
      network->LogProbs(m, &other, &fresh);
      ASSERT_EQ(logp, fresh) << "decision " << decisions << ", " << feasible << " feasible";
    }
    m.Step(static_cast<int>(std::max_element(logp.begin(), logp.end()) - logp.begin()));
    ++decisions;
  }
  EXPECT_GT(few, 0);
  EXPECT_GT(many, 50);
}

}  // namespace
}  // namespace mrta::infer
