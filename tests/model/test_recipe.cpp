// Recipes: parsing and its errors, references, and a three-stage recipe interrupted and
// resumed that must equal the uninterrupted run.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "../test_support.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/files.h"
#include "mrta/train/library.h"
#include "mrta/train/recipe.h"

namespace mrta::train {
namespace {

namespace fs = std::filesystem;

const TrainingLibrary& Library() { return LinkedTrainingLibrary(); }

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/mrta_recipe_" + name;
  fs::remove_all(d);
  return d;
}

// A tiny pooled CAM in three stages: behaviour cloning of slack, REINFORCE from it with a
// decaying rate, then REINFORCE at a lower rate with a generated selection set.
const char* kTiny = R"(# a tiny recipe for tests
[data sel]
generator=paper
tasks=12
count=6
seed=77

[common]
model.model=cam
model.context=pooled
model.embed=32
model.heads=4
model.layers=1
model.feed_forward=64
model.robots=0
model.actions=timely
model.dynamic=slack
tasks_min=10
tasks_max=14
robots_min=2
robots_max=4
batch=8
instances_per_epoch=16
baseline_instances=16
validation_instances=8
threads=1
learning_rate=1e-3

[stage clone]
imitate=slack
epochs=1
seed=11

[stage reinforce]
init=@clone
epochs=2
lr_decay=0.5
seed=12

[stage select]
init=@reinforce
epochs=2
learning_rate=1e-4
lr_steps=1:5e-5
seed=13
selection=@sel:3
)";

std::string WriteRecipe(const std::string& dir, const std::string& text) {
  fs::create_directories(dir);
  const std::string file = dir + "/tiny.recipe";
  std::ofstream(file) << text;
  return file;
}

using test::Lines;

/// A metrics line without its wall-clock fields (instances per second, part times).
std::string WithoutTimes(std::string line) {
  for (const char* key : {"\"instances_per_s\":", "\"time_sampling_s\":", "\"time_baseline_s\":",
                          "\"time_forward_backward_s\":", "\"time_optimizer_s\":", "\"time_baseline_test_s\":"}) {
    const size_t at = line.find(key);
    if (at == std::string::npos) continue;
    const size_t end = line.find_first_of(",}", at + std::strlen(key));
    line.erase(at, end - at);
  }
  return line;
}

TEST(Recipe, ParsesSectionsAndResolvesReferences) {
  const Recipe r = Recipe::Parse(kTiny, "tiny.recipe");
  ASSERT_EQ(r.data.size(), 1u);
  EXPECT_EQ(r.data[0].spec.tasks, 12);
  EXPECT_EQ(r.data[0].spec.seed, 77u);
  ASSERT_EQ(r.stages.size(), 3u);
  EXPECT_EQ(r.stages[1].name, "reinforce");
  const TrainConfig c = r.StageConfig(2, "/runs/x");
  EXPECT_EQ(c.init, "/runs/x/reinforce/policy-best.bin");
  EXPECT_EQ(c.selection, "/runs/x/data/sel.jsonl:3");
  EXPECT_EQ(c.learningRate, 1e-4);  // the stage's own key wins over [common]
  EXPECT_EQ(c.epochs, 2);
  EXPECT_EQ(r.StageConfig(1, "D").lrDecay, 0.5);
  EXPECT_DOUBLE_EQ(r.StageConfig(1, "D").LearningRateAt(2), 1e-3 * 0.25);
  EXPECT_EQ(c.LearningRateAt(0), 1e-4);
  EXPECT_EQ(c.LearningRateAt(1), 5e-5);
  EXPECT_EQ(c.LearningRateAt(7), 5e-5);
}

TEST(Recipe, ErrorsNameTheFileLineAndProblem) {
  auto error = [](const std::string& text) {
    try {
      Recipe::Parse(text, "r.recipe");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("[stage a]\nepochs=1\n[stage a]\n"), "r.recipe:3: the name 'a' is used twice");
  EXPECT_EQ(error("epochs=1\n"), "r.recipe:1: key=value before any section");
  EXPECT_EQ(error("[data d]\ntasks=nan\n[stage a]\n"), "r.recipe:2: [data d] tasks must be a whole number within 1..100000");
  EXPECT_EQ(error("[frobnicate]\n"), "r.recipe:1: unknown section [frobnicate] (data, common, stage, override)");
  EXPECT_EQ(error("[data d]\n"), "r.recipe:0: a recipe needs at least one [stage NAME]");
  EXPECT_EQ(error("[stage a]\ninit=@b\n[stage b]\n"),
            "r.recipe: [stage a] init=@b: @b is neither a [data] section nor an earlier stage");
  EXPECT_EQ(error("[stage a]\nlr_decay=2\n"), "r.recipe: [stage a] lr_decay must be in (0, 1]");
  EXPECT_EQ(error("[stage a]\nlr_steps=3:1e-5,2:1e-6\n"), "r.recipe: [stage a] lr_steps=3:1e-5,2:1e-6: the epochs must increase");
  EXPECT_EQ(error("[stage a]\nlr_steps=3\n"),
            "r.recipe: [stage a] lr_steps=3: each entry is EPOCH:RATE (a whole epoch >= 0, a rate > 0), got '3'");
  EXPECT_EQ(error("[stage a]\nbatchsize=2\n"), "r.recipe: [stage a] unknown config key 'batchsize'");
}

TEST(Recipe, InterruptedAndResumedEqualsStraight) {
  const std::string work = Dir("work");
  const std::string file = WriteRecipe(work, kTiny);
  const std::string straight = work + "/straight", halves = work + "/halves";
  RecipeRun::Start(file, straight, Library())->Run(nullptr, {}, {});
  ASSERT_TRUE(fs::exists(straight + "/policy.bin") || fs::exists(straight + "/recipe.json"));

  // Stop in the middle of the second stage's first epoch, then in the third stage, and
  // finish; each resume starts from the recipe directory alone.
  std::vector<std::string> started;
  {
    auto run = RecipeRun::Start(file, halves, Library());
    std::atomic<bool> stop{false};
    int steps = 0;
    run->Run(
        &stop, [&](size_t, const std::string& name) { started.push_back(name); },
        [&](const RecipeMetric& m) { stop = m.stage == "reinforce" && ++steps >= 1; });
    EXPECT_EQ(run->StagesDone(), 1u);
  }
  EXPECT_EQ(started, (std::vector<std::string>{"clone", "reinforce"}));
  {
    auto run = RecipeRun::Resume(halves, Library());
    std::atomic<bool> stop{false};
    run->Run(&stop, [&](size_t, const std::string& name) { started.push_back(name); },
             [&](const RecipeMetric& m) { stop = m.stage == "select" && m.metric.json.find("\"type\":\"epoch\"") != std::string::npos; });
    EXPECT_EQ(run->StagesDone(), 2u);
  }
  RecipeRun::Resume(halves, Library())->Run(nullptr, [&](size_t, const std::string& name) { started.push_back(name); }, {});
  EXPECT_EQ(started, (std::vector<std::string>{"clone", "reinforce", "reinforce", "select", "select"}));

  for (const char* stage : {"clone", "reinforce", "select"}) {
    const std::string a = straight + "/" + stage, b = halves + "/" + stage;
    EXPECT_EQ(infer::WeightFile::Read(a + "/policy-last.bin").Serialize(),
              infer::WeightFile::Read(b + "/policy-last.bin").Serialize())
        << stage;
    const std::vector<std::string> la = Lines(a + "/metrics.jsonl"), lb = Lines(b + "/metrics.jsonl");
    ASSERT_EQ(la.size(), lb.size()) << stage;
    for (size_t i = 0; i < la.size(); ++i) EXPECT_EQ(WithoutTimes(la[i]), WithoutTimes(lb[i])) << stage << " line " << i;
  }
  // The decaying rate: the second epoch of `reinforce` trains at half the first's.
  const std::vector<std::string> lines = Lines(straight + "/reinforce/metrics.jsonl");
  EXPECT_NE(lines.front().find("\"lr\":0.001,"), std::string::npos) << lines.front();
  EXPECT_NE(lines.back().find("\"type\":\"epoch\""), std::string::npos);
  EXPECT_NE(lines[lines.size() - 2].find("\"lr\":0.0005,"), std::string::npos) << lines[lines.size() - 2];
  const std::vector<std::string> select = Lines(straight + "/select/metrics.jsonl");
  EXPECT_NE(select.front().find("\"lr\":0.0001,"), std::string::npos) << select.front();
  EXPECT_NE(select[select.size() - 2].find("\"lr\":5e-05,"), std::string::npos) << select[select.size() - 2];
  // The last stage's selection set was generated, and the summary names every stage.
  EXPECT_EQ(sim::ReadWholeFile(straight + "/data/sel.jsonl"), sim::ReadWholeFile(halves + "/data/sel.jsonl"));
  EXPECT_EQ(sim::ReadWholeFile(straight + "/recipe.json"),
            [&] {
              std::string s = sim::ReadWholeFile(halves + "/recipe.json");
              for (size_t at; (at = s.find(halves)) != std::string::npos;) s.replace(at, halves.size(), straight);
              return s;
            }());
  EXPECT_EQ(sim::ReadWholeFile(straight + "/policy.bin"), sim::ReadWholeFile(straight + "/select/policy-best.bin"));
  // A second start on the same directory is refused.
  EXPECT_THROW(RecipeRun::Start(file, halves, Library()), std::invalid_argument);
  fs::remove_all(work);
}

// A recipe run directory is locked as a run directory is: a second RecipeRun is refused
// with the holder's PID; the [data] sections are checked as sim::Generate checks them.
TEST(Recipe, OneRecipeRunPerDirectoryAndCheckedData) {
  const std::string work = Dir("locked");
  const std::string file = WriteRecipe(work, kTiny);
  {
    auto run = RecipeRun::Start(file, work + "/run", Library());
    try {
      RecipeRun::Resume(work + "/run", Library());
      ADD_FAILURE() << "a recipe run in use was resumed";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another trainer (PID " + std::to_string(::getpid())),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_NO_THROW(RecipeRun::Resume(work + "/run", Library()));
  try {
    Recipe::Parse("[data big]\ngenerator=paper\ntasks=100000\ncount=1000\n[stage s]\nepochs=1\n", "big.recipe");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "big.recipe: [data big] count: tasks x count is at most 5e7 per set (100000 x 1000); generate several sets");
  }
}

}  // namespace
}  // namespace mrta::train
