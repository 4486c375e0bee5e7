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
