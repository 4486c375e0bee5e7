// The trainer imitating: a teacher then REINFORCE, fleet splits, accumulated steps.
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

}  // namespace
}  // namespace mrta::train
