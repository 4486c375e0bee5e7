// The trainer on tiny runs: metrics, checkpoints, exact resumption, interruption, baselines,
// config errors, init=, and the trainer on a thread.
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
