// The one reader and writer (mrta/sim/files.h): what a path may be and what happens to
// it. Writing keeps a symlink a link (its target written), a FIFO or device what it is,
// a file's mode; reading refuses devices and oversized files before reading and never
// waits for ever on a FIFO; stale temporary files of dead processes are removed, never
// a live one's; and the strict reading of whole numbers (mrta/sim/numbers.h).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <limits>
#include <thread>

#include "mrta/io/scenario_io.h"
#include "mrta/io/trace_io.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/numbers.h"

namespace mrta::sim {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string Dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("mrta-test-files-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

mode_t LMode(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0 ? st.st_mode : 0;
}

TEST(WriteFile, KeepsTheModeOfTheFileItReplaces) {
  const std::string f = Dir("mode") + "/out.jsonl";
  WriteFileAtomic(f, "old");
  ::chmod(f.c_str(), 0640);
  WriteFileAtomic(f, "new");
  EXPECT_EQ(LMode(f) & 07777, 0640u);
  EXPECT_EQ(ReadWholeFile(f), "new");
}

TEST(WriteFile, WritesASymlinksTargetAndKeepsTheLink) {
  const std::string d = Dir("link");
  fs::create_directories(d + "/real");
  WriteFileAtomic(d + "/real/target", "old");
  fs::create_symlink("real/target", d + "/link");
  fs::create_symlink(d + "/link", d + "/chain");
  WriteFileAtomic(d + "/chain", "through two links");
  EXPECT_TRUE(S_ISLNK(LMode(d + "/link")));
  EXPECT_TRUE(S_ISLNK(LMode(d + "/chain")));
  EXPECT_EQ(ReadWholeFile(d + "/real/target"), "through two links");
  // The temporary file lives in the target's directory, and is gone.
  EXPECT_EQ(std::distance(fs::directory_iterator(d + "/real"), fs::directory_iterator()), 1);
  // A dangling link creates its target.
  fs::create_symlink("real/new", d + "/dangling");
  WriteFileAtomic(d + "/dangling", "created");
  EXPECT_TRUE(S_ISLNK(LMode(d + "/dangling")));
  EXPECT_EQ(ReadWholeFile(d + "/real/new"), "created");
}

TEST(WriteFile, WritesAFifoInPlaceAndRefusesOneWithoutAReader) {
  const std::string fifo = Dir("fifo") + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto t0 = Clock::now();
  try {
    WriteFileAtomic(fifo, "nobody reads");
    ADD_FAILURE() << "a FIFO without a reader was written";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("without a reader"), std::string::npos) << e.what();
  }
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(2));
  std::string got;
  std::thread reader([&] { got = ReadWholeFile(fifo); });
  bool written = false;
  for (int i = 0; i < 400 && !written; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    try {
      WriteFileAtomic(fifo, "through the FIFO");
      written = true;
    } catch (const std::runtime_error&) {
      // The reader has not opened it yet.
    }
  }
  reader.join();
  EXPECT_TRUE(written);
  EXPECT_EQ(got, "through the FIFO");
  EXPECT_TRUE(S_ISFIFO(LMode(fifo)));
}

TEST(WriteFile, WritesADeviceInPlace) {
  if (::geteuid() != 0) GTEST_SKIP() << "making a device node needs root";
  const std::string null = Dir("dev") + "/null";
  ASSERT_EQ(::mknod(null.c_str(), S_IFCHR | 0666, makedev(1, 3)), 0);  // /dev/null's numbers, made here
  WriteFileAtomic(null, "gone");
  GeneratorSpec spec;
  spec.tasks = 3;
  spec.count = 1;
  io::SaveScenarios(null, Generate(spec));
  EXPECT_TRUE(S_ISCHR(LMode(null)));
}

TEST(WriteFile, RefusesADirectoryAndAnEmptyPathAndWritesStandardOutput) {
  const std::string d = Dir("dir");
  EXPECT_THROW(WriteFileAtomic(d, "x"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(d));
  EXPECT_THROW(WriteFileAtomic("", "x"), std::runtime_error);
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const int saved = ::dup(STDOUT_FILENO);
  ::dup2(fds[1], STDOUT_FILENO);
  WriteFileAtomic("-", "to standard output");
  ::dup2(saved, STDOUT_FILENO);
  ::close(fds[1]);
  char buf[64] = {0};
  EXPECT_EQ(std::string(buf, static_cast<size_t>(::read(fds[0], buf, sizeof buf))), "to standard output");
  ::close(fds[0]);
  ::close(saved);
}

TEST(ReadFile, RefusesWhatIsNoRegularFileAndWhatIsTooLarge) {
  const std::string d = Dir("read");
  // A FIFO without a writer: an error after the idle timeout, not a wait for ever; a
  // weight-like reader (no pipes) refuses it at once.
  const std::string fifo = d + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto t0 = Clock::now();
  EXPECT_THROW(ReadWholeFile(fifo, {kMaxDataFileBytes, sim::Pipes::kRead, "dataset", 200}), std::runtime_error);
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(3));
  try {
    ReadWholeFile(fifo, {kMaxWeightFileBytes, sim::Pipes::kRefuse, "weight file"});
    ADD_FAILURE() << "a FIFO read as a weight file";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), fifo + ": not a regular file (a FIFO or pipe); a weight file must be a regular file");
  }
  // Larger than the limit: refused from its size, nothing read (a sparse file).
  const std::string big = d + "/big";
  const int fd = ::open(big.c_str(), O_WRONLY | O_CREAT, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ftruncate(fd, 20 * kMiB), 0);
  ::close(fd);
  try {
    ReadWholeFile(big, {kMaxTextFileBytes, sim::Pipes::kRead, "recipe"});
    ADD_FAILURE() << "a 20 MB recipe was read";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), big + ": 21 MB, more than the 16.8 MB a recipe may have");
  }
  EXPECT_THROW(ReadWholeFile(d), std::runtime_error);
  if (::geteuid() == 0) {
    const std::string zero = d + "/zero";
    ASSERT_EQ(::mknod(zero.c_str(), S_IFCHR | 0666, makedev(1, 5)), 0);  // /dev/zero's numbers
    try {
      io::LoadScenarios(zero);
      ADD_FAILURE() << "a device read as a dataset";
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("not a regular file (a character device)"), std::string::npos) << e.what();
    }
  }
  // /proc files report a size of 0 and are read to their end.
  EXPECT_FALSE(ReadWholeFile("/proc/self/cmdline").empty());
}

TEST(SameFile, FollowsSymlinksAndHardLinksAndIgnoresDevices) {
  const std::string d = Dir("same");
  WriteFileAtomic(d + "/a", "x");
  WriteFileAtomic(d + "/b", "x");
  fs::create_symlink(d + "/a", d + "/link");
  fs::create_hard_link(d + "/a", d + "/hard");
  EXPECT_TRUE(SameFile(d + "/a", d + "/link"));
  EXPECT_TRUE(SameFile(d + "/hard", d + "/link"));
  EXPECT_FALSE(SameFile(d + "/a", d + "/b"));
  EXPECT_FALSE(SameFile(d + "/a", d + "/missing"));
  EXPECT_FALSE(SameFile("", ""));
}

TEST(StaleTempFiles, OnlyThoseOfDeadProcessesGo) {
  const std::string d = Dir("stale");
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const std::string self = std::to_string(::getpid());
  for (const std::string& name : {"checkpoint.bin.tmp" + std::to_string(dead), "policy-best.bin.tmp" + self,
                                  std::string("metrics.jsonl.tmp1"), std::string("notes.tmp"), std::string("x.tmp12a")}) {
    WriteFileAtomic(d + "/" + name, "x");
  }
  EXPECT_EQ(RemoveStaleTempFiles(d), 1);
  EXPECT_FALSE(fs::exists(d + "/checkpoint.bin.tmp" + std::to_string(dead)));
  for (const std::string& kept : {"policy-best.bin.tmp" + self, std::string("metrics.jsonl.tmp1"), std::string("notes.tmp"),
                                  std::string("x.tmp12a")}) {
    EXPECT_TRUE(fs::exists(d + "/" + kept)) << kept;
  }
  EXPECT_EQ(RemoveStaleTempFiles(d + "/missing"), 0);
}

TEST(Json, InvalidUtf8IsWrittenReplacedNotThrown) {
  GeneratorSpec spec;
  spec.tasks = 3;
  spec.count = 1;
  Scenario s = GeneratePaper(spec)[0];
  s.name = "bad \xff\xfe name";
  const std::string json = io::ScenarioToJson(s);
  EXPECT_NE(json.find("bad \xef\xbf\xbd\xef\xbf\xbd name"), std::string::npos) << json;  // U+FFFD for each byte
  std::vector<std::string> warnings;
  EXPECT_EQ(io::ParseScenario(json, "x", &warnings).name, "bad \xef\xbf\xbd\xef\xbf\xbd name");
  io::TraceRecord t;
  t.policy = "cam:/tmp/\xff.bin";
  EXPECT_NE(io::TraceToJson(t).find("cam:/tmp/\xef\xbf\xbd.bin"), std::string::npos);
}

TEST(WholeNumbers, OneStrictReading) {
  int64_t v = 0;
  EXPECT_EQ(ParseWholeNumber("42", 0, 100, &v), "");
  EXPECT_EQ(v, 42);
  EXPECT_EQ(ParseWholeNumber("-5", -10, 10, &v), "");
  EXPECT_EQ(v, -5);
  EXPECT_EQ(ParseWholeNumber("101", 0, 100, &v), "101 is out of range 0..100");
  for (const char* bad : {"1e3", "0x10", "+1", " 1", "1 ", "", "-", "2.5", "abc"}) {
    EXPECT_NE(ParseWholeNumber(bad, -100, 100, &v), "") << bad;
  }
  uint64_t u = 0;
  EXPECT_EQ(ParseWholeNumber("18446744073709551615", std::numeric_limits<uint64_t>::max(), &u), "");
  EXPECT_EQ(u, std::numeric_limits<uint64_t>::max());
  EXPECT_EQ(ParseWholeNumber("18446744073709551616", std::numeric_limits<uint64_t>::max(), &u),
            "18446744073709551616 is out of range 0..18446744073709551615");
  EXPECT_EQ(ParseWholeNumber("99999999999999999999", std::numeric_limits<uint64_t>::max(), &u),
            "99999999999999999999 is out of range 0..18446744073709551615");
  EXPECT_EQ(ParseWholeNumber("-1", std::numeric_limits<uint64_t>::max(), &u),
            "-1 is negative; expected a whole number in 0..18446744073709551615");
}

}  // namespace
}  // namespace mrta::sim
