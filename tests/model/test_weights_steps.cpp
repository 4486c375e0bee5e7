// Weight files read in pieces (WeightFileReader, the web page's frames) and by their
// header alone (WeightFile::ReadConfig): the same file and the same messages as
// WeightFile::Read.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrta/infer/weights.h"
#include "weights_support.h"

namespace mrta::infer {
namespace {

/// `bytes` written to a file of the test's own; its path.
std::string WriteBytes(const std::string& bytes, const std::string& name = "mrta_steps.bin") {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

/// Read's message for `path` ("" if it reads).
std::string ReadError(const std::string& path) {
  try {
    WeightFile::Read(path);
  } catch (const WeightError& e) {
    return e.what();
  }
  return "";
}

/// WeightFileReader's message for `path` ("" if it reads; then `out` holds the file),
/// and the pieces it took in `steps`.
std::string SteppedError(const std::string& path, int* steps, WeightFile* out = nullptr) {
  WeightFileReader reader(path);
  *steps = 0;
  try {
    for (bool done = false; !done;) {
      done = reader.Step();
      ++*steps;
    }
  } catch (const WeightError& e) {
    return e.what();
  }
  const WeightFile w = reader.Take();
  if (out) *out = w;
  return "";
}

TEST(WeightFileReader, ReadsInPiecesWhatReadReads) {
  // About 3.3 MB: the checksum and the tensors take several pieces each.
  const WeightFile w = RandomWeights(ModelKind::kAm, ContextKind::kPooled, 256, 8);
  const std::string bytes = w.Serialize();
  ASSERT_GT(bytes.size(), 3 * WeightFileReader::kStepBytes);
  const std::string path = WriteBytes(bytes);
  int steps = 0;
  WeightFile stepped;
  ASSERT_EQ(SteppedError(path, &steps, &stepped), "");
  // The read, the header, pieces of the checksum and of the tensors, their check.
  const int pieces = static_cast<int>(bytes.size() / WeightFileReader::kStepBytes);
  EXPECT_GE(steps, 2 + pieces + 2);  // a piece of tensors may be more than kStepBytes
  EXPECT_EQ(stepped.Serialize(), WeightFile::Read(path).Serialize());
  EXPECT_EQ(stepped.Serialize(), bytes);
}

TEST(WeightFileReader, GivesReadsMessages) {
  const std::string good = RandomWeights(ModelKind::kAm, ContextKind::kPooled, 256, 8).Serialize();
  std::vector<std::string> bad;
  for (size_t cut : {size_t{0}, size_t{5}, size_t{12}, size_t{40}, good.size() / 3, good.size() - 5, good.size() - 1}) {
    bad.push_back(good.substr(0, cut));
  }
  sim::Rng rng(11);
  for (int i = 0; i < 60; ++i) {
    std::string flipped = good;
    // Half in the header and config, where the messages differ most.
    const size_t at = i % 2 ? rng.Below(200) : rng.Below(good.size());
    flipped[at] ^= static_cast<char>(1 + rng.Below(255));
    bad.push_back(flipped);
  }
  WeightFile nan = RandomWeights(ModelKind::kCam, ContextKind::kPaper);
  nan.tensors["dec.out.weight"].data[3] = std::nanf("");
  bad.push_back(nan.Serialize());
  for (const std::string& bytes : bad) {
    const std::string path = WriteBytes(bytes);
    int steps = 0;
    const std::string read = ReadError(path);
    ASSERT_FALSE(read.empty());
    ASSERT_EQ(SteppedError(path, &steps), read);
  }
  int steps = 0;
  EXPECT_EQ(SteppedError(::testing::TempDir() + "/no-such-file.bin", &steps),
            ReadError(::testing::TempDir() + "/no-such-file.bin"));
}

TEST(WeightFileReader, TakeBeforeTheEndIsALogicError) {
  WeightFileReader reader(WriteBytes(RandomWeights(ModelKind::kCam, ContextKind::kPooled).Serialize()));
  reader.Step();
  EXPECT_THROW(reader.Take(), std::logic_error);
}

TEST(WeightFileReadConfig, ReadsTheHeaderAlone) {
  const WeightFile w = RandomWeights(ModelKind::kAm, ContextKind::kPooled);
  std::string bytes = w.Serialize();
  EXPECT_EQ(WeightFile::ReadConfig(WriteBytes(bytes)).ToText(), w.config.ToText());
  // The body is not read: a corrupted tensor still gives the config (Read refuses it).
  bytes[bytes.size() - 40] ^= 0x40;
  const std::string corrupted = WriteBytes(bytes);
  EXPECT_EQ(WeightFile::ReadConfig(corrupted).kind, ModelKind::kAm);
  EXPECT_THROW(WeightFile::Read(corrupted), WeightError);
  EXPECT_THROW(WeightFile::ReadConfig(WriteBytes("not weights at all")), WeightError);
  EXPECT_THROW(WeightFile::ReadConfig(WriteBytes(bytes.substr(0, 14))), WeightError);
  EXPECT_THROW(WeightFile::ReadConfig(::testing::TempDir()), WeightError);  // a directory
  EXPECT_THROW(WeightFile::ReadConfig(::testing::TempDir() + "/no-such-file.bin"), WeightError);
}

}  // namespace
}  // namespace mrta::infer
