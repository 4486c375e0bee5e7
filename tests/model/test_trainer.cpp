// The trainer on tiny runs: metrics, checkpoints, exact resumption, interruption, config errors.
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <chrono>
#include <fstream>
#include <functional>
#include <thread>

#include "mrta/infer/policy.h"
#include "../test_support.h"
#include "mrta/infer/weights.h"
#include "mrta/io/scenario_io.h"
#include "mrta/eval/evaluate.h"
#include "mrta/eval/statistics.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"
#include "mrta/train/init.h"
#include "mrta/train/trainer.h"

namespace mrta::train {
namespace {

namespace fs = std::filesystem;

TrainConfig Tiny(infer::ModelKind kind, infer::ContextKind context) {
  TrainConfig c;
  c.model.kind = kind;
  c.model.context = context;
  c.model.embed = 32;
  c.model.heads = 4;
  c.model.layers = 1;
  c.model.feedForward = 64;
  c.model.robots = context == infer::ContextKind::kPaper ? 4 : 0;
  c.tasksMin = 15;
  c.tasksMax = context == infer::ContextKind::kPaper ? 15 : 25;
  c.robotsMin = context == infer::ContextKind::kPaper ? 4 : 2;
  c.robotsMax = context == infer::ContextKind::kPaper ? 4 : 6;
  c.epochs = 2;
  c.batch = 8;
  c.instancesPerEpoch = 24;
  c.baselineInstances = 16;
  c.validationInstances = 8;
  c.threads = 1;
  c.learningRate = 1e-3;
  return c;
}

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/mrta_train_" + name;
  fs::remove_all(d);
  return d;
}

using test::Lines;

/// A number field of a metrics line (NaN when absent or null).
double Field(const std::string& line, const std::string& key) {
  const size_t at = line.find("\"" + key + "\":");
  return at == std::string::npos ? std::nan("") : std::strtod(line.c_str() + at + key.size() + 3, nullptr);
}

/// Runs `t` until it has written an epoch line (or the run ends), then stops it.
void RunToEpochEnd(Trainer& t) {
  std::atomic<bool> stop{false};
  t.Run(&stop, [&](const Metric& m) { stop = m.json.find("\"type\":\"epoch\"") != std::string::npos; });
}

// A trainer runs OpenBLAS's calls on the calling thread (its idle workers busy-wait and
// slowed the epoch by about 10 %): checked where OpenBLAS is the BLAS loaded.
TEST(Trainer, UsesOneBlasThread) {
  using GetThreads = int (*)();
  const auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (get == nullptr) GTEST_SKIP() << "the BLAS loaded is not OpenBLAS";
  if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr) GTEST_SKIP() << "OPENBLAS_NUM_THREADS is set";
  const std::string dir = Dir("blas");
  Trainer t(Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled), dir);
  EXPECT_EQ(get(), 1);
  fs::remove_all(dir);
}

TEST(Trainer, RunsWritesMetricsAndPolicies) {
  for (auto [kind, context] : {std::pair{infer::ModelKind::kCam, infer::ContextKind::kPaper},
                               std::pair{infer::ModelKind::kAm, infer::ContextKind::kPooled}}) {
    TrainConfig c = Tiny(kind, context);
    c.warmup = kind == infer::ModelKind::kAm;
    const std::string dir = Dir(std::string(infer::ModelKindName(kind)));
    Trainer trainer(c, dir);
    int steps = 0, epochs = 0;
    trainer.Run(nullptr, [&](const Metric& m) {
      steps += m.json.find("\"type\":\"step\"") != std::string::npos;
      epochs += m.json.find("\"type\":\"epoch\"") != std::string::npos;
    });
    EXPECT_EQ(steps, 6);
    EXPECT_EQ(epochs, 2);
    EXPECT_EQ(trainer.Epoch(), 2);
    const std::vector<std::string> lines = Lines(dir + "/metrics.jsonl");
    ASSERT_EQ(lines.size(), 8u);
    for (const char* key : {"\"loss\":", "\"grad_norm\":", "\"entropy\":", "\"instances_per_s\":", "\"baseline_cost\":"}) {
      EXPECT_NE(lines[0].find(key), std::string::npos) << key;
    }
    EXPECT_NE(lines[3].find("\"validation_cost\":"), std::string::npos);
    EXPECT_NE(lines[3].find("\"p_value\":"), std::string::npos);
    EXPECT_EQ(infer::WeightFile::Read(dir + "/policy-best.bin").Validate(), "");
    EXPECT_EQ(infer::WeightFile::Read(dir + "/policy-last.bin").config.ToText(), c.model.ToText());
  }
}

TEST(Trainer, ResumeContinuesExactly) {
  const TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  const std::string straight = Dir("straight"), halves = Dir("halves");
  Trainer(c, straight).Run(nullptr);

  // Stop after two steps (mid-epoch), resume, stop again after the first epoch, resume.
  {
    Trainer t(c, halves);
    std::atomic<bool> stop{false};
    int seen = 0;
    t.Run(&stop, [&](const Metric&) { stop = ++seen >= 2; });
  }
  {
    auto t = Trainer::Resume(halves);
    RunToEpochEnd(*t);
    EXPECT_EQ(t->Epoch(), 1);
  }
  Trainer::Resume(halves)->Run(nullptr);

  const infer::WeightFile a = infer::WeightFile::Read(straight + "/policy-last.bin");
  const infer::WeightFile b = infer::WeightFile::Read(halves + "/policy-last.bin");
  EXPECT_EQ(a.Serialize(), b.Serialize()) << "resumed training diverged";
  EXPECT_EQ(Lines(straight + "/metrics.jsonl").size(), Lines(halves + "/metrics.jsonl").size());
}

TEST(Trainer, KeepsTheBaselineTestCostsWhileTheBaselineStays) {
  // A baseline never replaced (p < 1e-12 is out of reach here): from the second epoch on
  // the baseline test reuses the baseline's greedy costs. Resumed after every epoch, the
  // same run flies them again each time; every epoch line must agree.
  TrainConfig c = Tiny(infer::ModelKind::kAm, infer::ContextKind::kPaper);
  c.epochs = 3;
  c.baselinePValue = 1e-12;
  const std::string straight = Dir("kept"), resumed = Dir("flown");
  Trainer(c, straight).Run(nullptr);
  {
    Trainer t(c, resumed);
    RunToEpochEnd(t);
  }
  for (int e = 1; e < c.epochs; ++e) {
    auto t = Trainer::Resume(resumed);
    RunToEpochEnd(*t);
    EXPECT_EQ(t->Epoch(), e + 1);
  }
  auto epochLines = [](const std::string& dir) {
    std::vector<std::string> out;
    for (const std::string& line : Lines(dir + "/metrics.jsonl")) {
      if (line.find("\"type\":\"epoch\"") == std::string::npos) continue;
      // The fields that do not depend on the clock.
      std::string kept;
      for (const char* key : {"\"candidate_cost\":", "\"baseline_cost\":", "\"p_value\":", "\"baseline_replaced\":"}) {
        const size_t at = line.find(key);
        EXPECT_NE(at, std::string::npos) << key;
        if (at != std::string::npos) kept += line.substr(at, line.find_first_of(",}", at) - at) + " ";
      }
      out.push_back(kept);
    }
    return out;
  };
  const std::vector<std::string> a = epochLines(straight), b = epochLines(resumed);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a, b);
  for (const std::string& line : a) EXPECT_NE(line.find("\"baseline_replaced\":0"), std::string::npos) << line;
  // The baseline's cost on its unchanged set, the same every epoch.
  auto baselineCost = [](const std::string& fields) {
    const size_t at = fields.find("\"baseline_cost\":");
    return fields.substr(at, fields.find(' ', at) - at);
  };
  EXPECT_EQ(baselineCost(a[0]), baselineCost(a[1]));
  EXPECT_EQ(baselineCost(a[0]), baselineCost(a[2]));
}

TEST(Trainer, ResumeMayLowerTheLearningRateAndAddEpochs) {
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPaper);
  c.epochs = 1;
  const std::string dir = Dir("decay");
  Trainer(c, dir).Run(nullptr);
  EXPECT_THROW(Trainer::Resume(dir, "seed=9\n"), std::invalid_argument);
  EXPECT_THROW(Trainer::Resume(dir, "model.embed=64\n"), std::invalid_argument);
  EXPECT_THROW(Trainer::Resume(dir, "learning_rate=-1\n"), std::invalid_argument);
  auto t = Trainer::Resume(dir, "learning_rate=0.00025\nepochs=2\n");
  EXPECT_EQ(t->config().epochs, 2);
  t->Run(nullptr);
  EXPECT_EQ(t->Epoch(), 2);
  EXPECT_NE(sim::ReadWholeFile(dir + "/config.txt").find("learning_rate=0.00025"), std::string::npos);
  int decayed = 0;
  for (const std::string& line : Lines(dir + "/metrics.jsonl")) {
    if (line.find("\"epoch\":1,") != std::string::npos && line.find("\"type\":\"step\"") != std::string::npos) {
      EXPECT_NE(line.find("\"lr\":0.00025"), std::string::npos) << line;
      ++decayed;
    }
  }
  EXPECT_EQ(decayed, c.instancesPerEpoch / c.batch);
  fs::remove_all(dir);
}

// imitate=slack: the network learns to choose as the teacher (accuracy rises, the loss
// falls); resuming with imitate= cleared goes on with REINFORCE against the baseline.
TEST(Trainer, ImitationThenReinforce) {
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  c.model.actions = infer::ActionKind::kTimely;
  c.model.dynamic = infer::DynamicKind::kRivals;
  c.imitate = "slack";
  c.epochs = 4;
  c.learningRate = 3e-3;
  TrainConfig back;
  ASSERT_EQ(back.Apply(c.ToText()), "");
  EXPECT_EQ(back.ToText(), c.ToText());
  const std::string dir = Dir("imitate");
  Trainer(c, dir).Run(nullptr);
  std::vector<double> accuracy, loss;
  for (const std::string& line : Lines(dir + "/metrics.jsonl")) {
    if (line.find("\"type\":\"step\"") == std::string::npos) continue;
    accuracy.push_back(Field(line, "imitation_accuracy"));
    loss.push_back(Field(line, "loss"));
    EXPECT_NE(line.find("\"baseline_cost\":null"), std::string::npos) << "no baseline rollouts: " << line;
  }
  ASSERT_EQ(accuracy.size(), 12u);
  const double firstAcc = (accuracy[0] + accuracy[1] + accuracy[2]) / 3, lastAcc = (accuracy[9] + accuracy[10] + accuracy[11]) / 3;
  const double firstLoss = (loss[0] + loss[1] + loss[2]) / 3, lastLoss = (loss[9] + loss[10] + loss[11]) / 3;
  std::printf("imitation accuracy %.3f -> %.3f, loss %.3f -> %.3f\n", firstAcc, lastAcc, firstLoss, lastLoss);
  EXPECT_GT(lastAcc, firstAcc + 0.1);
  EXPECT_LT(lastLoss, 0.8 * firstLoss);

  EXPECT_THROW(Trainer::Resume(dir, "imitate=nobody\n"), std::invalid_argument);
  auto t = Trainer::Resume(dir, "imitate=\nepochs=5\n");
  EXPECT_TRUE(t->config().imitate.empty());
  t->Run(nullptr);
  const std::vector<std::string> lines = Lines(dir + "/metrics.jsonl");
  int reinforce = 0;
  for (const std::string& line : lines) {
    if (line.find("\"epoch\":4,") == std::string::npos || line.find("\"type\":\"step\"") == std::string::npos) continue;
    EXPECT_NE(line.find("\"imitation_accuracy\":null"), std::string::npos) << line;
    EXPECT_TRUE(std::isfinite(Field(line, "baseline_cost"))) << line;
    ++reinforce;
  }
  EXPECT_EQ(reinforce, 3);

  fs::remove_all(dir);
}

// samples=4: each instance flown four times; a mission's baseline is the mean of the
// other three, so a step's mean baseline equals its mean cost, with no baseline rollouts.
TEST(Trainer, LeaveOneOutBaselineOverSamplesOfOneInstance) {
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  c.samples = 4;
  TrainConfig back;
  ASSERT_EQ(back.Apply(c.ToText()), "");
  EXPECT_EQ(back.samples, 4);
  EXPECT_EQ(back.ToText(), c.ToText());
  const std::string dir = Dir("samples");
  Trainer(c, dir).Run(nullptr);
  int steps = 0, moved = 0;
  for (const std::string& line : Lines(dir + "/metrics.jsonl")) {
    if (line.find("\"type\":\"step\"") == std::string::npos) continue;
    ++steps;
    EXPECT_NEAR(Field(line, "baseline_cost"), Field(line, "cost"), 1e-9) << line;
    moved += std::fabs(Field(line, "loss")) > 1e-9;  // the samples differ: a gradient
  }
  EXPECT_EQ(steps, 6);
  EXPECT_GT(moved, 0);
  EXPECT_THROW(Trainer::Resume(dir, "samples=2\n"), std::invalid_argument);
  fs::remove_all(dir);
  c.samples = 3;
  EXPECT_NE(c.Check().find("samples must be >= 1 and divide batch"), std::string::npos);
  c.samples = 2;
  c.warmup = true;
  EXPECT_NE(c.Check().find("no warmup, no imitate"), std::string::npos);
}

// imitate_robots_min=N: steps with at least N robots imitate (labels, no baseline), the
// others learn with REINFORCE (here the leave-one-out baseline of samples=2); a new
// imitate= on resume ends the split.
TEST(Trainer, ImitationOnLargeFleetsOnly) {
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  c.model.actions = infer::ActionKind::kTimely;
  c.imitate = "slack";
  c.imitateFlyTeacher = false;
  c.samples = 2;
  EXPECT_NE(c.Check().find("no warmup, no imitate"), std::string::npos);
  c.imitateRobotsMin = 4;
  ASSERT_EQ(c.Check(), "");
  c.epochs = 3;
  TrainConfig back;
  ASSERT_EQ(back.Apply(c.ToText()), "");
  EXPECT_EQ(back.imitateRobotsMin, 4);
  EXPECT_EQ(back.ToText(), c.ToText());
  const std::string dir = Dir("split");
  Trainer(c, dir).Run(nullptr);
  int imitated = 0, reinforced = 0;
  for (const std::string& line : Lines(dir + "/metrics.jsonl")) {
    if (line.find("\"type\":\"step\"") == std::string::npos) continue;
    if (Field(line, "robots") >= 4) {
      const double accuracy = Field(line, "imitation_accuracy");
      EXPECT_TRUE(accuracy >= 0 && accuracy <= 1) << line;
      EXPECT_NE(line.find("\"baseline_cost\":null"), std::string::npos) << line;
      ++imitated;
    } else {
      EXPECT_NE(line.find("\"imitation_accuracy\":null"), std::string::npos) << line;
      EXPECT_NEAR(Field(line, "baseline_cost"), Field(line, "cost"), 1e-9) << line;  // leave-one-out
      ++reinforced;
    }
  }
  EXPECT_EQ(imitated + reinforced, 9);
  EXPECT_GT(imitated, 0);
  EXPECT_GT(reinforced, 0);
  // Clearing imitate= on resume clears the split too (else the config would be inconsistent).
  auto t = Trainer::Resume(dir, "imitate=\nepochs=4\n");
  EXPECT_EQ(t->config().imitateRobotsMin, 0);
  EXPECT_EQ(sim::ReadWholeFile(dir + "/config.txt").find("imitate_robots_min"), std::string::npos);
  fs::remove_all(dir);

  // imitate=deviate with the split: one label per repaired mission, so accuracy is 0 when
  // anything was labelled (the label is never greedy's choice) and the step is skipped otherwise.
  TrainConfig d = c;
  ASSERT_EQ(d.Apply("imitate=deviate\nimitate_samples=8\nepochs=2"), "");
  EXPECT_NE(d.ToText().find("imitate=deviate\nimitate_fly=policy\nimitate_samples=8\n"), std::string::npos) << d.ToText();
  const std::string deviateDir = Dir("deviate");
  Trainer(d, deviateDir).Run(nullptr);
  int deviateSteps = 0, repaired = 0;
  for (const std::string& line : Lines(deviateDir + "/metrics.jsonl")) {
    if (line.find("\"type\":\"step\"") == std::string::npos || Field(line, "robots") < 4) continue;
    const double missions = Field(line, "imitation_missions");
    EXPECT_GE(missions, 0) << line;
    EXPECT_LE(missions, d.batch / d.samples) << line;  // each instance once: the search is deterministic
    repaired += missions > 0;
    if (missions > 0) EXPECT_EQ(Field(line, "imitation_accuracy"), 0) << line;
    else EXPECT_NE(line.find("\"loss\":null"), std::string::npos) << line;
    ++deviateSteps;
  }
  std::printf("deviate: %d of %d imitating steps repaired a mission\n", repaired, deviateSteps);
  EXPECT_GT(deviateSteps, 0);
  fs::remove_all(deviateDir);

  // imitate_others=cam:FILE: the smaller fleets imitate a network instead of REINFORCE; here
  // the file the run starts from, with a learning rate too small to move it, so that the
  // network's greedy choice is the teacher's (almost) everywhere, on the states it samples.
  const std::string anchor = ::testing::TempDir() + "/mrta_anchor.bin";
  train::InitialWeights(d.model, 5).Write(anchor);
  TrainConfig a = d;
  a.samples = 1;
  ASSERT_EQ(a.Apply("imitate_others=cam:" + anchor + "\ninit=" + anchor + "\nlearning_rate=1e-9"), "");
  TrainConfig two = a;
  two.samples = 2;
  EXPECT_NE(two.Check().find("no warmup, no imitate"), std::string::npos);  // no REINFORCE step is left
  ASSERT_NE(a.ToText().find("imitate_others=cam:" + anchor + "\n"), std::string::npos);
  const std::string anchorDir = Dir("anchor");
  Trainer(a, anchorDir).Run(nullptr);
  int anchored = 0, deviated = 0;
  for (const std::string& line : Lines(anchorDir + "/metrics.jsonl")) {
    if (line.find("\"type\":\"step\"") == std::string::npos) continue;
    EXPECT_NE(line.find("\"baseline_cost\":null"), std::string::npos) << line;  // no step learns with REINFORCE
    if (Field(line, "robots") >= 4) {
      ++deviated;
      continue;
    }
    EXPECT_GE(Field(line, "imitation_accuracy"), 0.95) << line;
    EXPECT_EQ(Field(line, "imitation_missions"), a.batch) << line;  // every mission labelled
    EXPECT_TRUE(std::isfinite(Field(line, "loss"))) << line;
    ++anchored;
  }
  EXPECT_GT(anchored, 0);
  EXPECT_GT(deviated, 0);
  // A new imitate= without the split ends the anchor too; a bad teacher names the problem.
  auto resumed = Trainer::Resume(anchorDir, "imitate=slack\nepochs=3\n");
  EXPECT_EQ(resumed->config().imitateOthers, "");
  EXPECT_EQ(sim::ReadWholeFile(anchorDir + "/config.txt").find("imitate_others"), std::string::npos);
  resumed.reset();
  fs::remove_all(anchorDir);
  TrainConfig bad = d;
  bad.samples = 1;
  EXPECT_NE(bad.Apply("imitate_others=oracle").find("imitate_others=oracle is not a classical policy (random, feas-rnd"),
            std::string::npos);
  bad = d;
  bad.samples = 1;
  // A teacher file is read when the run is set up (a config naming a moved one still loads,
  // so that --resume can name another): the error names the key and the file, and the
  // run directory is not left behind.
  ASSERT_EQ(bad.Apply("imitate_others=cam:/nonexistent/anchor.bin"), "");
  const std::string missingDir = Dir("missing-teacher");
  try {
    Trainer(bad, missingDir);
    ADD_FAILURE() << "a missing teacher file started a run";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("imitate_others=cam:/nonexistent/anchor.bin: "), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(missingDir));
  // A teacher that cannot fly a mission (a paper network for 4 robots, fleets of 2..6)
  // stops the run with an error naming it, not std::terminate in a rollout thread.
  TrainConfig paperTeacher = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPaper);
  paperTeacher.model.actions = infer::ActionKind::kTimely;
  const std::string paperFile = ::testing::TempDir() + "/mrta_paper_teacher.bin";
  train::InitialWeights(paperTeacher.model, 6).Write(paperFile);
  bad = d;
  bad.samples = 1;
  bad.threads = 2;
  ASSERT_EQ(bad.Apply("imitate=slack\nimitate_robots_min=3\nimitate_robots_max=4\nimitate_others=cam:" + paperFile), "");
  const std::string paperDir = Dir("paper-teacher");
  try {
    Trainer(bad, paperDir).Run(nullptr);
    ADD_FAILURE() << "a paper teacher flew other fleet sizes";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("train: teacher imitate_others=cam:" + paperFile + " on "), std::string::npos)
        << e.what();
  }
  fs::remove_all(paperDir);
  bad = d;
  bad.samples = 1;
  bad.imitateRobotsMin = 0;
  EXPECT_NE(bad.Apply("imitate_others=slack").find("imitate_others=slack needs imitate_robots_min="), std::string::npos);
  bad = d;
  bad.samples = 1;
  EXPECT_NE(bad.Apply("imitate_others=slack\nwarmup=1").find("warmup=1 needs REINFORCE steps"), std::string::npos);

  // imitate_robots_max: a range of fleets in the middle imitates one teacher, the fleets
  // outside it another (two networks distilled into one); bad ranges are errors.
  TrainConfig pair = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  pair.model.actions = infer::ActionKind::kTimely;
  pair.threads = 2;  // the cached teachers are cloned by each rollout thread
  ASSERT_EQ(pair.Apply("imitate=slack\nimitate_fly=policy\nimitate_robots_min=3\nimitate_robots_max=4\n"
                       "imitate_others=cam:" + anchor + "\ninit=" + anchor + "\nlearning_rate=1e-9\nepochs=3"),
            "");
  TrainConfig back2;
  ASSERT_EQ(back2.Apply(pair.ToText()), "");
  EXPECT_EQ(back2.ToText(), pair.ToText());
  const std::string twoDir = Dir("pair-teachers");
  Trainer(pair, twoDir).Run(nullptr);
  int inside = 0, outside = 0;
  double insideAccuracy = 0;
  for (const std::string& line : Lines(twoDir + "/metrics.jsonl")) {
    if (line.find("\"type\":\"step\"") == std::string::npos) continue;
    EXPECT_NE(line.find("\"baseline_cost\":null"), std::string::npos) << line;
    const double accuracy = Field(line, "imitation_accuracy");
    EXPECT_TRUE(accuracy >= 0 && accuracy <= 1) << line;
    const double robots = Field(line, "robots");
    if (robots >= 3 && robots <= 4) {
      ++inside;
      insideAccuracy += accuracy;
    } else {
      EXPECT_GE(accuracy, 0.95) << line;  // the network itself labels its states
      ++outside;
    }
  }
  EXPECT_GT(inside, 0);
  EXPECT_GT(outside, 0);
  EXPECT_LT(insideAccuracy / std::max(1, inside), 0.9);  // slack labels there, not the network
  fs::remove_all(twoDir);
  for (const char* range : {"imitate_robots_max=1", "imitate_robots_min=2\nimitate_robots_max=6", "imitate_robots_max=7"}) {
    TrainConfig r = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
    const std::string problem = r.Apply(std::string("imitate=slack\n") + range);
    EXPECT_NE(problem.find("must split the fleets 2 .. 6: hold some and leave some out"), std::string::npos)
        << range << ": " << problem;
  }
  TrainConfig r = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  EXPECT_NE(r.Apply("imitate_robots_max=4").find("imitate_robots_max needs imitate="), std::string::npos);

  TrainConfig plain = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  EXPECT_NE(plain.Apply("imitate_robots_min=4").find("imitate_robots_min needs imitate="), std::string::npos);
  EXPECT_NE(plain.Apply("imitate=slack\nimitate_robots_min=-1").find("imitate_robots_min must be within 0..1000"),
            std::string::npos);
  // Fleets of 2..6: a split must leave both kinds of step.
  for (const char* n : {"2", "7"}) {
    TrainConfig split = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
    const std::string problem = split.Apply(std::string("imitate=slack\nimitate_robots_min=") + n);
    EXPECT_NE(problem.find("must split the fleets: within robots_min + 1 = 3 .. robots_max = 6"), std::string::npos)
        << problem;
  }
}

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

TEST(Trainer, ConfigErrorsAndExistingRuns) {
  TrainConfig c;
  EXPECT_NE(c.Apply("epochs=x").find("not an integer"), std::string::npos);
  EXPECT_NE(c.Apply("nonsense=1").find("unknown config key"), std::string::npos);
  EXPECT_NE(c.Apply("imitate=oracle").find(
                "is not deviate, a classical policy (random, feas-rnd, edf, nearest, slack) or a network policy"),
            std::string::npos);
  EXPECT_NE(c.Apply("imitate=deviate\nimitate_samples=0").find("imitate_samples must be within 1..1024"), std::string::npos);
  c = TrainConfig();
  // Keys of experiments that no shipped recipe uses are gone (docs/training.md).
  for (const char* gone : {"imitate=self", "imitate_temperature=0.5", "imitate_rescues=1", "dynamic_lr_scale=10"}) {
    TrainConfig fresh;
    EXPECT_NE(fresh.Apply(gone), "") << gone;
  }
  EXPECT_EQ(c.Apply("imitate=deviate\nimitate_samples=4"), "");
  {
    TrainConfig back;
    EXPECT_EQ(back.Apply(c.ToText()), "");
    EXPECT_EQ(back.imitateSamples, 4);
    EXPECT_EQ(back.ToText(), c.ToText());
  }
  EXPECT_NE(c.Apply("imitate_fly=both").find("imitate_fly=both is not teacher or policy"), std::string::npos);
  c = TrainConfig();
  EXPECT_NE(c.Apply("robots_min=10\nrobots_max=10").find("paper-context model flies exactly"), std::string::npos);
  EXPECT_EQ(c.Apply("model.context=pooled\nmodel.robots=0\nrobots_min=5\nrobots_max=30\ntasks_min=50\ntasks_max=300"), "");
  TrainConfig back;
  EXPECT_EQ(back.Apply(c.ToText()), "");
  EXPECT_EQ(back.ToText(), c.ToText());
  const std::string dir = Dir("twice");
  const TrainConfig tiny = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPaper);
  { Trainer t(tiny, dir); }
  EXPECT_THROW(Trainer(tiny, dir), std::invalid_argument);
  EXPECT_THROW(Trainer::Resume(Dir("missing")), std::exception);
}

/// Trains `c` to the end in a fresh Dir(name); returns the path of its policy-last.bin.
std::string TrainedPolicy(const TrainConfig& c, const std::string& name) {
  const std::string dir = Dir(name);
  Trainer(c, dir).Run(nullptr);
  return dir + "/policy-last.bin";
}

// accumulate=2 with a fleet split: the batches of a step alternate between the split's
// fleets and the others, the optimiser steps once per pair (grad_norm on the second),
// a stop waits for the pair, and a resumed run ends where an uninterrupted one does.
TEST(Trainer, AccumulatedStepsAlternateFleetsAndResumeExactly) {
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);  // 2..6 robots
  c.model.actions = infer::ActionKind::kTimely;
  c.imitate = "slack";
  c.imitateRobotsMax = 3;  // 2..3 imitate slack, 4..6 edf
  c.imitateOthers = "edf";
  c.imitateFlyTeacher = false;
  c.accumulate = 2;
  c.epochs = 1;
  c.instancesPerEpoch = 6 * c.batch;
  const std::string straight = Dir("accumulate_straight"), halves = Dir("accumulate_halves");
  Trainer(c, straight).Run(nullptr);
  const std::vector<std::string> lines = Lines(straight + "/metrics.jsonl");
  int steps = 0;
  for (const std::string& line : lines) {
    if (line.find("\"type\":\"step\"") == std::string::npos) continue;
    const int batch = static_cast<int>(Field(line, "batch")), robots = static_cast<int>(Field(line, "robots"));
    if (batch % 2 == 1) {
      EXPECT_LE(robots, 3) << line;
      EXPECT_NE(line.find("\"grad_norm\":null"), std::string::npos) << line;  // no optimiser step yet
    } else {
      EXPECT_GE(robots, 4) << line;
      EXPECT_GT(Field(line, "grad_norm"), 0.0) << line;
    }
    EXPECT_GT(Field(line, "imitation_accuracy"), 0.0) << line;
    ++steps;
  }
  EXPECT_EQ(steps, 6);
  {
    Trainer t(c, halves);
    std::atomic<bool> stop{false};
    int seen = 0;
    t.Run(&stop, [&](const Metric&) { stop = true, ++seen; });
    EXPECT_EQ(seen, 2);  // the stop after the first batch waited for the second
  }
  EXPECT_THROW(Trainer::Resume(halves, "accumulate=1\n"), std::invalid_argument);
  Trainer::Resume(halves)->Run(nullptr);
  EXPECT_EQ(infer::WeightFile::Read(straight + "/policy-last.bin").Serialize(),
            infer::WeightFile::Read(halves + "/policy-last.bin").Serialize());
  // Without accumulation (and alternation) the run ends elsewhere.
  TrainConfig single = c;
  single.accumulate = 1;
  EXPECT_NE(infer::WeightFile::Read(TrainedPolicy(single, "accumulate_single")).Serialize(),
            infer::WeightFile::Read(straight + "/policy-last.bin").Serialize());
  TrainConfig bad = c;
  bad.accumulate = 4;  // 6 batches per epoch
  EXPECT_NE(bad.Check().find("accumulate=4 must be >= 1 and divide the batches per epoch (6)"), std::string::npos)
      << bad.Check();
}

TEST(Trainer, InitStartsFromAWeightFileWithOtherActions) {
  const TrainConfig rules = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  const std::string first = TrainedPolicy(rules, "init_from");
  const infer::WeightFile from = infer::WeightFile::Read(first);
  TrainConfig c = rules;
  c.model.actions = infer::ActionKind::kTimely;
  c.init = first;
  c.seed = 99;  // the random initialisation it replaces would differ
  TrainConfig back;
  ASSERT_EQ(back.Apply(c.ToText()), "");
  EXPECT_EQ(back.init, c.init);
  EXPECT_EQ(back.model.actions, infer::ActionKind::kTimely);
  const std::string dir = Dir("init_to");
  Trainer t(c, dir);
  const infer::WeightFile start = t.CurrentWeights();
  EXPECT_EQ(start.config.actions, infer::ActionKind::kTimely);
  for (const auto& [name, tensor] : from.tensors) EXPECT_EQ(start.tensors.at(name).data, tensor.data) << name;
  t.Run(nullptr);
  EXPECT_EQ(infer::WeightFile::Read(dir + "/policy-best.bin").config.actions, infer::ActionKind::kTimely);

  // Gaining dynamic features: the file's tensors, the new maps at zero, the same decisions.
  TrainConfig dyn = c;
  dyn.model.dynamic = infer::DynamicKind::kSlack;
  Trainer withDynamic(dyn, Dir("init_dynamic"));
  const infer::WeightFile dw = withDynamic.CurrentWeights();
  for (const auto& [name, tensor] : from.tensors) EXPECT_EQ(dw.tensors.at(name).data, tensor.data) << name;
  for (const char* name : {"dec.dyn_glimpse.weight", "dec.dyn_logit.weight"}) {
    const std::vector<float>& v = dw.tensors.at(name).data;
    EXPECT_TRUE(std::all_of(v.begin(), v.end(), [](float x) { return x == 0.0f; })) << name;
  }

  // slack -> rivals: the two columns of each map kept, the rival column at zero; never back.
  const std::string slackFile = TrainedPolicy(dyn, "init_slack");
  const infer::WeightFile slackW = infer::WeightFile::Read(slackFile);
  TrainConfig riv = dyn;
  riv.model.dynamic = infer::DynamicKind::kRivals;
  riv.init = slackFile;
  const infer::WeightFile rw = Trainer(riv, Dir("init_rivals")).CurrentWeights();
  const std::vector<float>& trained = slackW.tensors.at("dec.dyn_logit.weight").data;
  ASSERT_TRUE(std::any_of(trained.begin(), trained.end(), [](float x) { return x != 0.0f; }));  // something to copy
  for (const char* name : {"dec.dyn_glimpse.weight", "dec.dyn_logit.weight"}) {
    const infer::Tensor& to = rw.tensors.at(name);
    const infer::Tensor& from2 = slackW.tensors.at(name);
    ASSERT_EQ(to.shape, (std::vector<int64_t>{from2.shape[0], 3}));
    for (int64_t i = 0; i < to.shape[0]; ++i) {
      EXPECT_EQ(to.data[i * 3], from2.data[i * 2]) << name;
      EXPECT_EQ(to.data[i * 3 + 1], from2.data[i * 2 + 1]) << name;
      EXPECT_EQ(to.data[i * 3 + 2], 0.0f) << name;
    }
  }
  // rivals -> last (trained first, so there is something to copy): three columns kept,
  // the last-chance column at zero; and a `last` run trains (its rollouts record the flags).
  const std::string rivalsTrained = TrainedPolicy(riv, "init_rivals_trained");
  const infer::WeightFile rivalsW = infer::WeightFile::Read(rivalsTrained);
  TrainConfig lastC = riv;
  lastC.model.dynamic = infer::DynamicKind::kLast;
  lastC.init = rivalsTrained;
  const infer::WeightFile lw = infer::WeightFile::Read(TrainedPolicy(lastC, "init_last"));
  const infer::WeightFile lw0 = Trainer(lastC, Dir("init_last0")).CurrentWeights();
  for (const char* name : {"dec.dyn_glimpse.weight", "dec.dyn_logit.weight"}) {
    const infer::Tensor& to = lw0.tensors.at(name);
    const infer::Tensor& from3 = rivalsW.tensors.at(name);
    ASSERT_EQ(to.shape, (std::vector<int64_t>{from3.shape[0], 4}));
    bool rivalColumn = false;
    for (int64_t i = 0; i < to.shape[0]; ++i) {
      for (int f = 0; f < 3; ++f) EXPECT_EQ(to.data[i * 4 + f], from3.data[i * 3 + f]) << name;
      rivalColumn = rivalColumn || from3.data[i * 3 + 2] != 0.0f;
      EXPECT_EQ(to.data[i * 4 + 3], 0.0f) << name;
    }
    EXPECT_TRUE(rivalColumn) << name;  // the rival column was trained, and copied
    const std::vector<float>& after = lw.tensors.at(name).data;
    bool learned = false;
    for (int64_t i = 0; i < to.shape[0]; ++i) learned = learned || after[i * 4 + 3] != 0.0f;
    EXPECT_TRUE(learned) << name;  // the last-chance column received gradients
  }
  const std::string rivalsFile = ::testing::TempDir() + "/mrta_train_rivals.bin";
  rw.Write(rivalsFile);
  TrainConfig fewer = dyn;  // rivals -> slack, slack -> none: features lost
  fewer.init = rivalsFile;
  EXPECT_THROW(Trainer(fewer, Dir("init_lose")), std::invalid_argument);
  fewer.model.dynamic = infer::DynamicKind::kNone;
  fewer.init = slackFile;
  EXPECT_THROW(Trainer(fewer, Dir("init_lose")), std::invalid_argument);

  // A paper context to a pooled one: the encoder and the decoder's node maps kept, the
  // context map's own-state and current-node columns kept and the rest at zero, the
  // other robots' map left at its random start; pooled back to paper is refused.
  TrainConfig paper = Tiny(infer::ModelKind::kAm, infer::ContextKind::kPaper);
  const std::string paperFile = TrainedPolicy(paper, "init_paper");
  const infer::WeightFile pw = infer::WeightFile::Read(paperFile);
  TrainConfig pooled = Tiny(infer::ModelKind::kAm, infer::ContextKind::kPooled);
  pooled.model.dynamic = infer::DynamicKind::kRivals;
  pooled.init = paperFile;
  const std::string pooledDir = Dir("init_pooled");
  Trainer toPooled(pooled, pooledDir);
  const infer::WeightFile tw = toPooled.CurrentWeights();
  EXPECT_EQ(tw.config.context, infer::ContextKind::kPooled);
  for (const auto& [name, tensor] : pw.tensors) {
    if (name == "dec.ctx.weight") continue;
    EXPECT_EQ(tw.tensors.at(name).data, tensor.data) << name;
  }
  const infer::Tensor& ctxFrom = pw.tensors.at("dec.ctx.weight");
  const infer::Tensor& ctxTo = tw.tensors.at("dec.ctx.weight");
  const int64_t keep = infer::kOwnFeatures + pooled.model.embed;
  ASSERT_EQ(ctxTo.shape[1], pooled.model.ContextSize());
  ASSERT_GT(ctxFrom.shape[1], keep);
  for (int64_t i = 0; i < ctxTo.shape[0]; ++i) {
    for (int64_t j = 0; j < ctxTo.shape[1]; ++j) {
      const float want = j < keep ? ctxFrom.data[i * ctxFrom.shape[1] + j] : 0.0f;
      ASSERT_EQ(ctxTo.data[i * ctxTo.shape[1] + j], want) << i << ", " << j;
    }
  }
  const std::vector<float>& otherW = tw.tensors.at("dec.other.weight").data;
  EXPECT_TRUE(std::any_of(otherW.begin(), otherW.end(), [](float x) { return x != 0.0f; }));
  toPooled.Run(nullptr);  // and it trains
  const std::string pooledFile = pooledDir + "/policy-last.bin";
  TrainConfig toPaper = paper;
  toPaper.init = pooledFile;
  EXPECT_THROW(Trainer(toPaper, Dir("init_back")), std::invalid_argument);

  TrainConfig other = c;
  other.model.embed = 64;
  try {
    Trainer bad(other, Dir("init_bad"));
    ADD_FAILURE() << "an init file of another architecture was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("has another architecture"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mrta::train

namespace mrta::train {
namespace {

bool WaitFor(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(TrainerThread, StartPauseResumeStopWithMetricsAndSnapshots) {
  TrainConfig c = Tiny(infer::ModelKind::kCam, infer::ContextKind::kPooled);
  c.epochs = 50;
  const std::string dir = Dir("thread");
  TrainerThread t(std::make_unique<Trainer>(c, dir));
  EXPECT_EQ(t.state(), TrainerThread::State::kIdle);
  EXPECT_EQ(t.Snapshot(), nullptr);
  t.Start();
  std::vector<std::string> lines;
  size_t next = 0;
  ASSERT_TRUE(WaitFor([&] { next = t.MetricsSince(next, &lines); return lines.size() >= 3; }, 60));
  ASSERT_NE(t.Snapshot(), nullptr);
  EXPECT_EQ(t.Snapshot()->config().ToText(), c.model.ToText());

  t.Pause();
  ASSERT_TRUE(WaitFor([&] { return t.state() == TrainerThread::State::kPaused; }, 60));
  next = t.MetricsSince(next, &lines);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::vector<std::string> none;
  EXPECT_EQ(t.MetricsSince(next, &none), next) << "trained while paused";
  EXPECT_TRUE(std::filesystem::exists(dir + "/checkpoint.bin"));

  t.Resume();
  ASSERT_TRUE(WaitFor([&] { return t.MetricsSince(next, &none) > next; }, 60));
  t.Stop();
  ASSERT_TRUE(WaitFor([&] { return t.state() == TrainerThread::State::kStopped; }, 60));
  // The stopped run resumes from its directory.
  auto again = Trainer::Resume(dir);
  EXPECT_LT(again->Epoch(), 50);
}

TEST(TrainerThread, RunsToTheEnd) {
  TrainerThread t(std::make_unique<Trainer>(Tiny(infer::ModelKind::kCam, infer::ContextKind::kPaper), Dir("thread_end")));
  t.Start();
  ASSERT_TRUE(WaitFor([&] { return t.state() == TrainerThread::State::kDone; }, 120)) << t.Error();
  std::vector<std::string> lines;
  EXPECT_EQ(t.MetricsSince(0, &lines), 8u);
}

}  // namespace
}  // namespace mrta::train
