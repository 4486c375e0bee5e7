// The weight-file format: round trip, and a clear WeightError (never a crash) for
// truncated, corrupted, wrong-version and wrong-architecture files. Plus the Eigen
// network's basic contract on weights made here without LibTorch.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "mrta/infer/network.h"
#include "mrta/infer/policy.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"

namespace mrta::infer {
namespace {

WeightFile RandomWeights(ModelKind kind, ContextKind context, int embed = 16, int heads = 2, uint64_t seed = 1) {
  WeightFile w;
  w.config.kind = kind;
  w.config.context = context;
  w.config.embed = embed;
  w.config.heads = heads;
  w.config.layers = 2;
  w.config.feedForward = 24;
  w.config.robots = context == ContextKind::kPaper ? 3 : 0;
  sim::Rng rng(seed);
  for (const TensorSpec& s : ArchitectureTensors(w.config)) {
    Tensor t;
    t.shape = s.shape;
    t.data.resize(static_cast<size_t>(t.Size()));
    const bool var = s.name.find("running_var") != std::string::npos;
    for (float& v : t.data) v = static_cast<float>(var ? rng.Uniform(0.5, 1.5) : rng.Uniform(-0.3, 0.3));
    w.tensors[s.name] = std::move(t);
  }
  return w;
}

/// A paper-distribution problem of `tasks` tasks flown by `robots` UAVs.
std::shared_ptr<const sim::Problem> SmallProblem(int tasks, int robots) {
  sim::GeneratorSpec spec;
  spec.tasks = tasks;
  spec.count = 1;
  spec.fleet.robots = robots;
  return std::make_shared<const sim::Problem>(sim::Generate(spec)[0], sim::RuleSet::kPaper);
}

std::string ErrorOf(const std::string& bytes) {
  try {
    WeightFile::Parse(bytes, "w.bin");
  } catch (const WeightError& e) {
    return e.what();
  }
  return "";
}

TEST(Weights, RoundTripThroughAFile) {
  const WeightFile w = RandomWeights(ModelKind::kAm, ContextKind::kPooled);
  ASSERT_EQ(w.Validate(), "");
  const std::string path = ::testing::TempDir() + "/mrta_w.bin";
  w.Write(path);
  const WeightFile back = WeightFile::Read(path);
  EXPECT_EQ(back.config.ToText(), w.config.ToText());
  ASSERT_EQ(back.tensors.size(), w.tensors.size());
  for (const auto& [name, t] : w.tensors) {
    EXPECT_EQ(back.tensors.at(name).shape, t.shape);
    EXPECT_EQ(back.tensors.at(name).data, t.data);
  }
  EXPECT_EQ(back.Serialize(), w.Serialize());
}

TEST(Weights, EveryTruncationAndByteFlipIsACleanError) {
  const std::string good = RandomWeights(ModelKind::kCam, ContextKind::kPaper).Serialize();
  ASSERT_EQ(ErrorOf(good), "");
  for (size_t cut = 0; cut < good.size(); ++cut) {
    const std::string msg = ErrorOf(good.substr(0, cut));
    ASSERT_FALSE(msg.empty()) << "truncated at " << cut << " parsed";
    ASSERT_EQ(msg.rfind("w.bin: ", 0), 0u) << msg;
  }
  sim::Rng rng(5);
  for (int i = 0; i < 3000; ++i) {
    std::string bad = good;
    bad[rng.Below(bad.size())] ^= static_cast<char>(1 + rng.Below(255));
    ASSERT_FALSE(ErrorOf(bad).empty()) << "a flipped byte went unnoticed";
  }
}

TEST(Weights, NamesTheProblem) {
  WeightFile w = RandomWeights(ModelKind::kCam, ContextKind::kPaper);
  std::string bytes = w.Serialize();
  EXPECT_NE(ErrorOf("hello world, not weights").find("not an MRTA weight file"), std::string::npos);
  std::string v2 = bytes;
  v2[8] = 2;  // version field, then fix the checksum
  v2.resize(v2.size() - 4);
  const uint32_t crc = Crc32(v2.data(), v2.size());
  for (int i = 0; i < 4; ++i) v2 += static_cast<char>((crc >> (8 * i)) & 0xFF);
  EXPECT_NE(ErrorOf(v2).find("version 2, this build reads version 1"), std::string::npos);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  EXPECT_NE(ErrorOf(flipped).find("corrupted (checksum mismatch)"), std::string::npos);

  WeightFile missing = w;
  missing.tensors.erase("enc.f.weight");
  EXPECT_NE(ErrorOf(missing.Serialize()).find("tensor 'enc.f.weight' of the cam/paper architecture is missing"),
            std::string::npos);
  WeightFile shape = w;
  shape.tensors["dec.ctx.weight"].shape = {16, 5};
  shape.tensors["dec.ctx.weight"].data.resize(80);
  EXPECT_NE(ErrorOf(shape.Serialize()).find("'dec.ctx.weight' has shape [16, 5]"), std::string::npos);
  WeightFile extra = w;
  extra.tensors["enc.layers.0.wq.weight"] = w.tensors.at("enc.f.weight");
  EXPECT_NE(ErrorOf(extra.Serialize()).find("is not part of the cam/paper architecture"), std::string::npos);
  WeightFile nan = w;
  nan.tensors["dec.out.weight"].data[3] = std::nanf("");
  EXPECT_NE(ErrorOf(nan.Serialize()).find("non-finite"), std::string::npos);
  EXPECT_THROW(WeightFile::Read(::testing::TempDir() + "/no-such-file.bin"), WeightError);
}

TEST(Weights, ParameterCountsOfThePapersCam) {
  WeightFile w;  // default config: the paper's CAM, 20 robots
  int64_t encoder = 0;
  for (const TensorSpec& s : ArchitectureTensors(w.config)) {
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    if (s.block == "encoder" && s.name.rfind("enc.depot", 0) != 0) encoder += n;
  }
  EXPECT_EQ(encoder, 17536);  // the paper's "~17,400": 3*128+128 + 3*128+128 + 128*128+128
}

TEST(Network, LogProbsAreADistributionOverFeasibleNodes) {
  for (ModelKind kind : {ModelKind::kCam, ModelKind::kAm}) {
    for (ContextKind context : {ContextKind::kPaper, ContextKind::kPooled}) {
      const Network net(RandomWeights(kind, context));
      const auto problem = SmallProblem(40, 3);
      sim::Mission m(problem);
      Encoding enc;
      net.Encode(*problem, &enc);
      std::vector<float> logp;
      while (!m.Done()) {
        net.LogProbs(m, &enc, &logp);
        double total = 0;
        for (int k = 0; k < problem->NumNodes(); ++k) {
          if (m.IsFeasible(k)) {
            total += std::exp(logp[k]);
          } else {
            ASSERT_TRUE(std::isinf(logp[k]));
          }
        }
        ASSERT_NEAR(total, 1.0, 1e-5);
        m.Step(m.FeasibleNodes()[0]);
      }
    }
  }
}

TEST(Network, PaperContextRefusesAnotherFleetSize) {
  const Network net(RandomWeights(ModelKind::kCam, ContextKind::kPaper));  // 3 robots
  const auto problem = SmallProblem(10, 4);
  sim::Mission m(problem);
  Encoding enc;
  net.Encode(*problem, &enc);
  std::vector<float> logp;
  EXPECT_THROW(net.LogProbs(m, &enc, &logp), std::invalid_argument);
}

TEST(Policy, SpecsDecodingModesAndErrors) {
  const std::string path = ::testing::TempDir() + "/mrta_pooled.bin";
  RandomWeights(ModelKind::kCam, ContextKind::kPooled).Write(path);
  EXPECT_EQ(MakeNetworkPolicyFromSpec("edf"), nullptr);
  EXPECT_THROW(MakeNetworkPolicyFromSpec("am:" + path), WeightError);  // a CAM file
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:" + path + ",fast"), std::invalid_argument);
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:" + path + ",t=0"), std::invalid_argument);
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:/no/such.bin"), WeightError);

  sim::GeneratorSpec spec;
  spec.tasks = 50;
  spec.count = 6;
  spec.fleet.robots = 4;
  std::vector<std::shared_ptr<const sim::Problem>> problems;
  for (const sim::Scenario& s : sim::Generate(spec)) problems.push_back(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  auto greedy = MakeNetworkPolicyFromSpec("cam:" + path);
  auto sample = MakeNetworkPolicyFromSpec("cam:" + path + ",sample,t=1.5");
  auto best = MakeNetworkPolicyFromSpec("cam:" + path + ",best=8,threads=2");
  const auto g1 = sim::EvaluatePolicy(problems, *greedy, 1, 1), g2 = sim::EvaluatePolicy(problems, *greedy, 2, 2);
  const auto s1 = sim::EvaluatePolicy(problems, *sample, 1, 1), s2 = sim::EvaluatePolicy(problems, *sample, 1, 2);
  const auto b1 = sim::EvaluatePolicy(problems, *best, 1, 1), b2 = sim::EvaluatePolicy(problems, *best, 1, 2);
  for (size_t i = 0; i < problems.size(); ++i) {
    EXPECT_EQ(g1[i].outcome.distanceKm, g2[i].outcome.distanceKm);  // greedy ignores the seed
    EXPECT_EQ(s1[i].outcome.distanceKm, s2[i].outcome.distanceKm);  // sampling is reproducible
    EXPECT_EQ(b1[i].outcome.distanceKm, b2[i].outcome.distanceKm);
  }
  double sampleMean = 0, bestMean = 0;
  for (size_t i = 0; i < problems.size(); ++i) sampleMean += s1[i].outcome.cost, bestMean += b1[i].outcome.cost;
  EXPECT_LT(bestMean, sampleMean);  // the best of 8 beats one sample on average
}

}  // namespace
}  // namespace mrta::infer
