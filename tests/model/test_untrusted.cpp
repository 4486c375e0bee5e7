// The model side of untrusted input: the weight reader bounds every allocation by the
// file's size and the format's limits (and says how large a tensor is), refuses what is
// not a regular file, records the training ranges in optional keys; the one parser of
// policy specs; the warnings for scenarios outside a network's training; the memory a
// mission would need, said before it is allocated.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "mrta/infer/policy.h"
#include "mrta/infer/training_range.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/files.h"
#include "weights_support.h"

namespace mrta::infer {
namespace {

namespace fs = std::filesystem;

void PutU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}

/// A weight file of one tensor named "t" of `shape` with `floats` floats of data, the
/// checksum right: a structure the reader must judge by itself.
std::string OneTensorFile(const std::vector<int64_t>& shape, size_t floats) {
  std::string out("MRTAWTS\0", 8);
  PutU32(out, kWeightFormatVersion);
  const std::string cfg = ModelConfig().ToText();
  PutU32(out, static_cast<uint32_t>(cfg.size()));
  out += cfg;
  PutU32(out, 1);
  PutU32(out, 1);
  out += "t";
  PutU32(out, static_cast<uint32_t>(shape.size()));
  for (int64_t d : shape) {
    for (int i = 0; i < 8; ++i) out += static_cast<char>((static_cast<uint64_t>(d) >> (8 * i)) & 0xFF);
  }
  out += std::string(floats * 4, '\0');
  PutU32(out, Crc32(out.data(), out.size()));
  return out;
}

TEST(Untrusted, TensorSizesAreCheckedWholeAndWithoutOverflow) {
  // 2^40 elements: said as such (it used to be "needs 4194304 bytes", the first dimension's).
  EXPECT_EQ(ErrorOf(OneTensorFile({1 << 20, 1 << 20}, 4)),
            "w.bin: tensor 0 't' of shape [1048576, 1048576] has more than 268435456 elements (the format's limit)");
  // Dimensions whose product overflows 64 bits.
  EXPECT_NE(ErrorOf(OneTensorFile({1ll << 31, 1ll << 31, 1ll << 31}, 0)).find("has more than"), std::string::npos);
  // Within the limit but not in the file: the whole tensor's bytes.
  EXPECT_EQ(ErrorOf(OneTensorFile({1000, 1000}, 10)),
            "w.bin: truncated (tensor 0 't' of shape [1000, 1000] needs 4000000 bytes, 40 left)");
}

TEST(Untrusted, AWeightFileMustBeARegularFile) {
  const std::string fifo = ::testing::TempDir() + "/mrta_weights.fifo";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    WeightFile::Read(fifo);  // returns at once: no writer is waited for
    ADD_FAILURE();
  } catch (const WeightError& e) {
    EXPECT_EQ(std::string(e.what()), fifo + ": not a regular file (a FIFO or pipe); a weight file must be a regular file");
  }
  EXPECT_THROW(WeightFile::Read(::testing::TempDir()), WeightError);
}

TEST(Untrusted, TrainedRangesAreOptionalKeys) {
  WeightFile w = RandomWeights(ModelKind::kCam, ContextKind::kPooled);
  const std::string old = w.Serialize();  // none recorded: as every file before them
  EXPECT_EQ(old.find("trained_"), std::string::npos);
  EXPECT_FALSE(WeightFile::Parse(old, "old.bin").trained.Recorded());
  w.trained = {100, 500, 5, 20};
  const WeightFile back = WeightFile::Parse(w.Serialize(), "new.bin");
  EXPECT_EQ(back.trained.tasksMin, 100);
  EXPECT_EQ(back.trained.robotsMax, 20);
  EXPECT_EQ(back.Serialize(), w.Serialize());
  EXPECT_EQ(back.config.ToText(), w.config.ToText());  // not part of the architecture
  // A bad key is an error naming it.
  std::string text = w.config.ToText() + "trained_tasks=9..3\ntrained_robots=1..2\n";
  WeightFile bad = w;
  bad.trained = {};
  std::string bytes = bad.Serialize();
  const std::string cfg = bad.config.ToText();
  bytes.replace(bytes.find(cfg) - 4, 4 + cfg.size(), [&] {
    std::string s;
    PutU32(s, static_cast<uint32_t>(text.size()));
    return s + text;
  }());
  bytes.resize(bytes.size() - 4);
  PutU32(bytes, Crc32(bytes.data(), bytes.size()));
  EXPECT_NE(ErrorOf(bytes).find("trained_tasks=9..3 is not trained_tasks=MIN..MAX"), std::string::npos) << ErrorOf(bytes);
  // Interpolation keeps what both were trained on.
  WeightFile b = w;
  b.trained = {50, 200, 10, 30};
  const WeightFile mixed = Interpolate(w, b, 0.5);
  EXPECT_EQ(mixed.trained.tasksMin, 50);
  EXPECT_EQ(mixed.trained.tasksMax, 500);
  EXPECT_EQ(mixed.trained.robotsMax, 30);
}

sim::Scenario Paper(int tasks, int robots) {
  sim::GeneratorSpec spec;
  spec.tasks = tasks;
  spec.count = 1;
  spec.fleet.robots = robots;
  return sim::Generate(spec)[0];
}

TEST(Untrusted, WarnsWhereAScenarioLiesOutsideTheTraining) {
  WeightFile pooled = RandomWeights(ModelKind::kCam, ContextKind::kPooled);
  EXPECT_TRUE(TrainingRangeWarnings(pooled, {Paper(200, 10)}).empty());  // the shipped recipes' defaults
  // One deadline of 1e20 h; a speed of 1000 km/h.
  sim::Scenario far = Paper(200, 10);
  far.tasks[7].deadlineH = 1e20;
  std::vector<std::string> w = TrainingRangeWarnings(pooled, {far});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].rfind("deadlines: deadline x speed / (10 x area side), the network's deadline feature, is ", 0), 0u);
  EXPECT_NE(w[0].find("..1e+20; trained on 0.1..1"), std::string::npos) << w[0];
  sim::Scenario fast = Paper(200, 10);
  fast.fleet.speedKmh = 1000;
  w = TrainingRangeWarnings(pooled, {fast});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("trained on 0.1..1"), std::string::npos);
  // Task counts and fleet sizes: the recorded ranges, else the defaults.
  w = TrainingRangeWarnings(pooled, {Paper(1000, 50)});
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0], "tasks: 1000, trained on 100..500");
  EXPECT_EQ(w[1], "fleet: 50 UAVs, trained on 5..20");
  pooled.trained = {20, 1000, 2, 60};
  EXPECT_TRUE(TrainingRangeWarnings(pooled, {Paper(1000, 50)}).empty());
  // Over a dataset: the span; a paper context: its own fleet size.
  const WeightFile paper = RandomWeights(ModelKind::kAm, ContextKind::kPaper);
  w = TrainingRangeWarnings(paper, {Paper(50, 3), Paper(200, 4)});
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0], "tasks: 50..200, trained on 200");
  EXPECT_EQ(w[1], "fleet: 3..4 UAVs, trained on 3 (a paper context flies no other fleet size)");
  // Range and capacity, which the training distribution fixes.
  sim::Scenario odd = Paper(200, 3);
  odd.fleet.rangeKm = 8;
  odd.fleet.capacity = 5;
  w = TrainingRangeWarnings(paper, {odd});
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0], "range: 8 area sides per tour (fleet.range / area side), trained on 4");
  EXPECT_EQ(w[1], "capacity: 5 kits per tour, trained on 10");
}

TEST(Untrusted, OneParserOfPolicySpecs) {
  EXPECT_FALSE(ParseNetworkSpec("edf"));
  EXPECT_FALSE(ParseNetworkSpec("nearest:x"));
  const NetworkSpec s = *ParseNetworkSpec("am:/x/y.bin,best=32,t=1.5,threads=2,actions=timely");
  EXPECT_EQ(s.kind, ModelKind::kAm);
  EXPECT_EQ(s.path, "/x/y.bin");
  EXPECT_EQ(s.decode.mode, DecodeOptions::Mode::kBestOf);
  EXPECT_EQ(s.decode.samples, 32);
  EXPECT_EQ(s.ToText(), "am:/x/y.bin,best=32,t=1.5,threads=2,actions=timely");
  EXPECT_EQ(ParseNetworkSpec(s.ToText())->ToText(), s.ToText());
  for (const char* bad : {"cam:F,best=0", "cam:F,best=1e1", "cam:F,best=-1", "cam:F,best=100001", "cam:F,t=0",
                          "cam:F,t=nan", "cam:F,threads=2000", "cam:F,fast", "cam:", "cam:F,actions=soon"}) {
    try {
      ParseNetworkSpec(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(std::string("policy '") + bad + "': ", 0), 0u) << e.what();
    }
  }
}

TEST(Untrusted, MemoryIsEstimatedBeforeEncoding) {
  ModelConfig am;
  am.kind = ModelKind::kAm;
  ModelConfig cam;
  // The AM's attention is quadratic: 100000 tasks need about 80 GB; the CAM's encoder is linear.
  EXPECT_GT(EncoderMemoryBytes(am, 100000), 7e10);
  EXPECT_LT(EncoderMemoryBytes(cam, 100000), 1e9);
  EXPECT_LT(EncoderMemoryBytes(am, 200), 1e7);
  const std::string problem = EncoderMemoryProblem(am, 100000);
  EXPECT_EQ(problem.rfind("an AM encoder on 100000 tasks needs about 80", 0), 0u) << problem;
  EXPECT_NE(problem.find("two 100001 x 100001 float matrices"), std::string::npos);
  EXPECT_EQ(EncoderMemoryProblem(cam, 100000), "");
}

}  // namespace
}  // namespace mrta::infer
