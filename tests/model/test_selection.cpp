// The trainer's selection sets: the mean rule, the reference and the weakest win.
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numeric>
#include <thread>

#include "../test_support.h"
#include "mrta/eval/evaluate.h"
#include "mrta/eval/statistics.h"
#include "mrta/infer/policy.h"
#include "mrta/infer/weights.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"
#include "mrta/train/init.h"
#include "mrta/train/trainer.h"
#include "mrta/train/trainer_thread.h"
#include "trainer_support.h"

namespace mrta::train {
namespace {

// Two selection files: `countA` paper scenarios of 20 tasks and 3 UAVs (seed), and
// `countB` of 16 tasks (seed - 1).
void WriteSelectionFiles(const std::string& a, const std::string& b, int countA, int countB, uint64_t seed) {
  sim::GeneratorSpec spec;
  spec.tasks = 20;
  spec.count = countA;
  spec.fleet.robots = 3;
  spec.seed = seed;
  io::SaveScenarios(a, sim::Generate(spec));
  spec.tasks = 16;
  spec.count = countB;
  spec.seed = seed - 1;
  io::SaveScenarios(b, sim::Generate(spec));
}

// selection=FILE:R,...: every epoch flies the files greedily; their mean cost decides
// policy-best.bin (the validation set still runs); bad entries and files are errors that
// name them; a resumed run may set another selection.
TEST(Trainer, SelectionSetPicksTheBestPolicy) {
  const std::string dir = Dir("selection");
  const std::string a = ::testing::TempDir() + "/mrta_selection_a.jsonl";
  const std::string b = ::testing::TempDir() + "/mrta_selection_b.jsonl";
  WriteSelectionFiles(a, b, 5, 3, 99);
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  c.epochs = 3;
  c.selection = a + ":2," + b;
  TrainConfig back;
  ASSERT_EQ(back.Apply(c.ToText()), "");
  EXPECT_EQ(back.selection, c.selection);
  Trainer(c, dir).Run(nullptr);
  double best = std::numeric_limits<double>::infinity();
  int epochs = 0;
  for (const std::string& line : Lines(dir + "/metrics.jsonl")) {
    if (line.find("\"type\":\"epoch\"") == std::string::npos) continue;
    ++epochs;
    const double s0 = Field(line, "selection_cost_0"), s1 = Field(line, "selection_cost_1");
    ASSERT_TRUE(std::isfinite(s0) && std::isfinite(s1)) << line;
    EXPECT_NEAR(Field(line, "selection_cost"), (s0 + s1) / 2, 1e-9) << line;
    best = std::min(best, Field(line, "selection_cost"));
    EXPECT_NEAR(Field(line, "best_selection_cost"), best, 1e-9) << line;
    EXPECT_TRUE(std::isfinite(Field(line, "validation_cost"))) << line;
  }
  EXPECT_EQ(epochs, 3);
  EXPECT_TRUE(fs::exists(dir + "/policy-best.bin"));

  // Resuming with another selection forgets the old best: the next epoch's is the best.
  auto t = Trainer::Resume(dir, "selection=" + b + "\nepochs=4\n");
  t->Run(nullptr);
  const std::vector<std::string> lines = Lines(dir + "/metrics.jsonl");
  const std::string& last = lines.back();
  ASSERT_NE(last.find("\"epoch\":3,"), std::string::npos) << last;
  EXPECT_EQ(Field(last, "selection_cost"), Field(last, "best_selection_cost")) << last;
  EXPECT_TRUE(std::isnan(Field(last, "selection_cost_1"))) << last;
  fs::remove_all(dir);

  // selection_reference: flown once per entry; only an epoch that beats it on every entry
  // (lower mean cost, no fewer complete missions) may become policy-best.bin. The tiny untrained network never beats slack; it beats
  // random on neither or both, and is then picked as before.
  for (const std::string reference : {"slack", "random"}) {
    TrainConfig r = c;
    r.epochs = 2;
    r.selectionReference = reference;
    TrainConfig again;
    ASSERT_EQ(again.Apply(r.ToText()), "");
    EXPECT_EQ(again.selectionReference, reference);
    const std::string refDir = Dir("selection-ref-" + reference);
    Trainer(r, refDir).Run(nullptr);
    int beats = 0;
    for (const std::string& line : Lines(refDir + "/metrics.jsonl")) {
      if (line.find("\"type\":\"epoch\"") == std::string::npos) continue;
      bool beat = true;
      for (const std::string i : {"0", "1"}) {
        beat = beat && Field(line, "selection_cost_" + i) < Field(line, "reference_cost_" + i) &&
               Field(line, "selection_missions_" + i) >= Field(line, "reference_missions_" + i);
      }
      EXPECT_EQ(Field(line, "selection_beats_reference"), beat ? 1 : 0) << line;
      EXPECT_GE(Field(line, "reference_missions_0"), 0) << line;
      EXPECT_GE(Field(line, "selection_missions_1"), 0) << line;
      beats += beat;
    }
    std::printf("selection_reference=%s: beaten in %d of 2 epochs\n", reference.c_str(), beats);
    if (reference == "slack") {
      EXPECT_EQ(beats, 0);
    }
    EXPECT_EQ(fs::exists(refDir + "/policy-best.bin"), beats > 0) << reference;
    fs::remove_all(refDir);
  }
  TrainConfig noSelection = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  EXPECT_NE(noSelection.Apply("selection_reference=slack").find("needs selection="), std::string::npos);
  TrainConfig withSelection = c;
  EXPECT_NE(withSelection.Apply("selection_reference=oracle").find("is not a classical policy"), std::string::npos);

  TrainConfig bad = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  EXPECT_NE(bad.Apply("selection=" + a + ":x").find("robots after ':' must be a whole number"), std::string::npos);
  bad.selection = ::testing::TempDir() + "/no_such_selection.jsonl";
  const std::string badDir = Dir("selection-bad");
  try {
    Trainer(bad, badDir);
    ADD_FAILURE() << "a missing selection file must throw";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_selection.jsonl"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(badDir)) << "a run that cannot start leaves no directory behind";
  TrainConfig paper = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPaper);
  paper.selection = a;  // 3 robots, the model flies 4
  try {
    Trainer(paper, Dir("selection-paper"));
    ADD_FAILURE() << "a fleet the paper-context model cannot fly must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("add :4 to the entry"), std::string::npos) << e.what();
  }
  fs::remove(a);
  fs::remove(b);
}

// selection_rule=win: the epochs that beat the reference are ranked by their weakest
// win, the smallest over the entries of the bootstrap probability that the epoch's mean
// cost on 100 missions drawn from the entry is lower than the reference's. The logged
// probabilities are recomputed here from missions flown by eval::EvaluatePolicy with
// policy-best.bin and the reference.
TEST(Trainer, WinSelectionRanksByTheWeakestWin) {
  const std::string a = ::testing::TempDir() + "/mrta_win_a.jsonl";
  const std::string b = ::testing::TempDir() + "/mrta_win_b.jsonl";
  WriteSelectionFiles(a, b, 12, 9, 97);
  // The win probability of `policy` against `reference` on each entry, from single missions.
  auto recompute = [&](const std::string& policy, const std::string& reference,
                       const std::vector<std::pair<std::string, int>>& entries) {
    const auto net = infer::MakeNetworkPolicyFromSpec("cam:" + policy);
    const auto ref = sim::MakeClassicalPolicy(reference);
    std::vector<double> out;
    for (const auto& [path, robots] : entries) {
      std::vector<std::shared_ptr<const sim::Problem>> problems;
      for (sim::Scenario& s : io::LoadScenarios(path).scenarios) {
        if (robots > 0) s.fleet.robots = robots;
        problems.push_back(std::make_shared<const sim::Problem>(std::move(s), sim::RuleSet::kPaper));
      }
      std::vector<double> costs, referenceCosts;
      for (const sim::MissionRecord& r : eval::EvaluatePolicy(problems, *net, 1, 1, eval::DecisionRecord::kDrop)) costs.push_back(r.outcome.cost);
      for (const sim::MissionRecord& r : eval::EvaluatePolicy(problems, *ref, 1, 1, eval::DecisionRecord::kDrop)) {
        referenceCosts.push_back(r.outcome.cost);
      }
      out.push_back(eval::BootstrapWinProbability(referenceCosts, costs, 100, 10000, 1));
    }
    return out;
  };
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  c.epochs = 4;
  c.selection = a + ":2," + b;
  c.selectionReference = "random";
  ASSERT_EQ(c.Apply("selection_rule=win"), "");
  TrainConfig back;
  ASSERT_EQ(back.Apply(c.ToText()), "");
  EXPECT_TRUE(back.selectionWin);
  EXPECT_NE(c.ToText().find("selection_rule=win\n"), std::string::npos);
  EXPECT_EQ(Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled).ToText().find("selection_rule"), std::string::npos);
  // Against random every epoch qualifies (and wins every draw); against nearest none does,
  // with probabilities strictly between 0 and 1 on some entry.
  const std::string dir = Dir("win");
  for (const std::string reference : {"nearest", "random"}) {
    TrainConfig r = c;
    r.selectionReference = reference;
    if (reference == "nearest") r.selection = a + ":4," + b + ":5";
    Trainer(r, dir).Run(nullptr);
    double best = -std::numeric_limits<double>::infinity();
    int qualifying = 0, between = 0;
    std::string last;
    for (const std::string& line : Lines(dir + "/metrics.jsonl")) {
      if (line.find("\"type\":\"epoch\"") == std::string::npos) continue;
      last = line;
      const double w0 = Field(line, "selection_win_0"), w1 = Field(line, "selection_win_1");
      ASSERT_TRUE(w0 >= 0 && w0 <= 1 && w1 >= 0 && w1 <= 1) << line;
      between += (w0 > 0 && w0 < 1) + (w1 > 0 && w1 < 1);
      EXPECT_EQ(Field(line, "selection_min_win"), std::min(w0, w1)) << line;
      EXPECT_EQ(line.find("best_selection_cost"), std::string::npos) << line;
      if (Field(line, "selection_beats_reference") == 1) {
        ++qualifying;
        best = std::max(best, std::min(w0, w1));
      }
      if (qualifying == 0) {
        EXPECT_NE(line.find("\"best_selection_min_win\":null"), std::string::npos) << line;
      } else {
        EXPECT_EQ(Field(line, "best_selection_min_win"), best) << line;
      }
    }
    std::printf("win selection against %s: %d of 4 epochs qualify, %d probabilities in (0, 1)\n", reference.c_str(),
                qualifying, between);
    const std::vector<std::pair<std::string, int>> entries =
        reference == "nearest" ? std::vector<std::pair<std::string, int>>{{a, 4}, {b, 5}}
                               : std::vector<std::pair<std::string, int>>{{a, 2}, {b, 0}};
    // The last epoch's probabilities, recomputed from its weights.
    const std::vector<double> lastWin = recompute(dir + "/policy-last.bin", reference, entries);
    EXPECT_EQ(lastWin[0], Field(last, "selection_win_0")) << last;
    EXPECT_EQ(lastWin[1], Field(last, "selection_win_1")) << last;
    if (reference == "nearest") {
      EXPECT_EQ(qualifying, 0);
      EXPECT_GT(between, 0);
      EXPECT_FALSE(fs::exists(dir + "/policy-best.bin"));
      fs::remove_all(dir);
      continue;
    }
    EXPECT_EQ(qualifying, 4);
    ASSERT_TRUE(fs::exists(dir + "/policy-best.bin"));
    const std::vector<double> bestWin = recompute(dir + "/policy-best.bin", reference, entries);
    EXPECT_EQ(std::min(bestWin[0], bestWin[1]), best);
  }

  // Resuming with the rule changed starts its own record; the rule needs a reference.
  auto t = Trainer::Resume(dir, "selection_rule=mean\nepochs=5\n");
  t->Run(nullptr);
  const std::string last = Lines(dir + "/metrics.jsonl").back();
  ASSERT_NE(last.find("\"epoch\":4,"), std::string::npos) << last;
  EXPECT_EQ(last.find("selection_min_win"), std::string::npos) << last;
  if (Field(last, "selection_beats_reference") == 1) {
    EXPECT_EQ(Field(last, "best_selection_cost"), Field(last, "selection_cost")) << last;
  }
  fs::remove_all(dir);
  TrainConfig noReference = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  noReference.selection = a;
  EXPECT_NE(noReference.Apply("selection_rule=win").find("selection_rule=win needs selection_reference="),
            std::string::npos);
  EXPECT_NE(noReference.Apply("selection_rule=worst").find("config selection_rule=worst is not mean or win"),
            std::string::npos);
  fs::remove(a);
  fs::remove(b);
}

}  // namespace
}  // namespace mrta::train
