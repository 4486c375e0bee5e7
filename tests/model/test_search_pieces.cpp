// Test-time search in pieces (Search::StepPiece, the web page's Improve plan): a frame's
// preparation a step at a time, a rollout a decision at a time, and the same search, bit
// for bit, as whole Steps (docs/search.md).
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "mrta/infer/search.h"
#include "mrta/sim/generators.h"

namespace mrta {
namespace {

const std::string kPolicies = std::string(MRTA_SOURCE_DIR) + "/assets/policies/";

/// A tight mission: 40 tasks, 2 UAVs (some tasks are missed).
std::shared_ptr<const sim::Problem> TightProblem(uint64_t seed) {
  sim::GeneratorSpec spec;
  spec.tasks = 40;
  spec.count = 1;
  spec.seed = seed;
  spec.fleet.robots = 2;
  return std::make_shared<const sim::Problem>(sim::GeneratePaper(spec)[0], sim::RuleSet::kPaper);
}

/// How a search is driven.
enum class Drive { kSteps, kPieces, kMixed };

/// What a search found and how many calls it took.
struct Found {
  infer::SearchBest best;
  int rollouts = 0, improvements = 0, calls = 0;
};

Found RunSearch(infer::Search& search, Drive drive) {
  Found f;
  for (;;) {
    // Mixed: two pieces, then a Step that finishes the one under way.
    const bool piece = drive == Drive::kPieces || (drive == Drive::kMixed && f.calls % 3 != 2);
    if (!(piece ? search.StepPiece() : search.Step())) break;
    ++f.calls;
  }
  EXPECT_FALSE(search.MidStep());
  f.best = search.Best();
  f.rollouts = search.Rollouts();
  f.improvements = search.Improvements();
  return f;
}

void ExpectSame(const Found& a, const Found& b, const std::string& what) {
  EXPECT_EQ(a.rollouts, b.rollouts) << what;
  EXPECT_EQ(a.improvements, b.improvements) << what;
  EXPECT_EQ(a.best.rollout, b.best.rollout) << what;
  EXPECT_EQ(a.best.symmetry, b.best.symmetry) << what;
  EXPECT_EQ(a.best.outcome.cost, b.best.outcome.cost) << what;
  EXPECT_EQ(a.best.outcome.distanceKm, b.best.outcome.distanceKm) << what;
  ASSERT_EQ(a.best.decisions.size(), b.best.decisions.size()) << what;
  for (size_t i = 0; i < a.best.decisions.size(); ++i) {
    EXPECT_EQ(a.best.decisions[i].robot, b.best.decisions[i].robot) << what << " decision " << i;
    EXPECT_EQ(a.best.decisions[i].node, b.best.decisions[i].node) << what << " decision " << i;
    EXPECT_EQ(a.best.decisions[i].timeH, b.best.decisions[i].timeH) << what << " decision " << i;
  }
}

TEST(SearchPieces, TheSameSearchAsWholeStepsForEveryGuideAndImprovement) {
  using Improve = infer::SearchOptions::Improve;
  std::vector<std::unique_ptr<infer::Guide>> guides;
  guides.push_back(infer::MakeNetworkGuide(infer::Network::Load(kPolicies + "cam-pooled.bin"), "cam"));
  guides.push_back(infer::MakeNetworkGuide(infer::Network::Load(kPolicies + "am-pooled.bin"), "am"));
  guides.push_back(infer::MakeSlackGuide());
  for (const auto& guide : guides) {
    for (Improve improve : {Improve::kNone, Improve::kBranch, Improve::kSample, Improve::kBeam}) {
      infer::SearchOptions o;
      o.budget.kind = infer::SearchBudget::Kind::kRollouts;
      o.budget.rollouts = 24;
      o.improve = improve;
      o.starts = 3;
      const std::string what = guide->Name() + " improve " + std::to_string(static_cast<int>(improve));
      const auto problem = TightProblem(3 + static_cast<uint64_t>(improve));
      infer::Search whole(problem, *guide, o, 9), pieces(problem, *guide, o, 9), mixed(problem, *guide, o, 9);
      const Found a = RunSearch(whole, Drive::kSteps), b = RunSearch(pieces, Drive::kPieces),
                  c = RunSearch(mixed, Drive::kMixed);
      ExpectSame(a, b, what + ", in pieces");
      ExpectSame(a, c, what + ", mixed");
      EXPECT_EQ(a.calls, a.rollouts) << what;
      // A piece is at most a decision of a rollout (branches start midway: 10 or more).
      EXPECT_GT(b.calls, 10 * b.rollouts) << what;
    }
  }
}

TEST(SearchPieces, FromAStateTheSameSearchAsWholeSteps) {
  const auto problem = TightProblem(5);
  const auto guide = infer::MakeNetworkGuide(infer::Network::Load(kPolicies + "cam-pooled.bin"), "cam");
  sim::Mission root(problem);
  for (int i = 0; i < 10; ++i) root.Step(root.FeasibleNodes()[root.FeasibleNodes().size() - 1]);
  infer::SearchOptions o;
  o.budget.kind = infer::SearchBudget::Kind::kRollouts;
  o.budget.rollouts = 20;
  infer::Search whole(root, *guide, o, 4), pieces(root, *guide, o, 4);
  ExpectSame(RunSearch(whole, Drive::kSteps), RunSearch(pieces, Drive::kPieces), "from a state");
}

TEST(SearchPieces, AGuidePreparedInStepsScoresAsOnePreparedWhole) {
  for (const char* file : {"cam-pooled.bin", "am-pooled.bin"}) {
    const auto network = infer::Network::Load(kPolicies + file);
    const auto problem = TightProblem(2);
    const auto whole = infer::MakeNetworkGuide(network, file), stepped = infer::MakeNetworkGuide(network, file);
    whole->Prepare(*problem);
    int steps = 1;
    while (!stepped->PrepareStep(*problem)) ++steps;
    EXPECT_GT(steps, 1) << file;  // the input embedding, then the decoder's precomputation at least
    const sim::Mission m(problem);
    const std::vector<float>*a = nullptr, *b = nullptr;
    const sim::NodeSpan na = whole->Score(m, &a);
    const std::vector<float> first = *a;
    const sim::NodeSpan nb = stepped->Score(m, &b);
    ASSERT_EQ(na.size(), nb.size());
    EXPECT_EQ(first, *b) << file;
  }
}

}  // namespace
}  // namespace mrta
