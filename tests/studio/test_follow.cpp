// The studio's follower of a metrics.jsonl another process writes (live/metrics_follower.h):
// complete lines only, appended lines as they come, and a fresh start when the file is
// replaced (a resumed run rewrites it) or cut; FIFOs and missing files are errors, never a
// block.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "live/metrics_follower.h"

namespace mrta::studio {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mrta-follow-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

void Append(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::app) << text; }

TEST(MetricsFollower, ReadsCompleteLinesAsTheyAreAppended) {
  const std::string dir = TempDir("append"), path = dir + "/metrics.jsonl";
  MetricsFollower f(path);
  MetricsFollower::Update u = f.Poll();
  EXPECT_NE(u.error.find("metrics.jsonl"), std::string::npos) << "a missing file is named";
  EXPECT_TRUE(u.lines.empty());

  Append(path, "{\"a\":1}\n{\"b\":");  // the writer is mid-line
  u = f.Poll();
  EXPECT_EQ(u.error, "");
  EXPECT_TRUE(u.restarted);
  EXPECT_EQ(u.lines, std::vector<std::string>{"{\"a\":1}"});
  u = f.Poll();
  EXPECT_FALSE(u.restarted);
  EXPECT_TRUE(u.lines.empty()) << "nothing new, and the half line waits";

  Append(path, "2}\n{\"c\":3}\n");
  u = f.Poll();
  EXPECT_FALSE(u.restarted);
  EXPECT_EQ(u.lines, (std::vector<std::string>{"{\"b\":2}", "{\"c\":3}"}));
  EXPECT_GT(f.modifiedAt(), 0);
  fs::remove_all(dir);
}

TEST(MetricsFollower, StartsAgainWhenTheFileIsReplacedOrCut) {
  const std::string dir = TempDir("replace"), path = dir + "/metrics.jsonl";
  Append(path, "one\ntwo\nthree\n");
  MetricsFollower f(path);
  EXPECT_EQ(f.Poll().lines.size(), 3u);
  // A resumed run writes the lines up to its checkpoint to a new file and renames it.
  Append(dir + "/metrics.jsonl.tmp", "one\ntwo\n");
  fs::rename(dir + "/metrics.jsonl.tmp", path);
  MetricsFollower::Update u = f.Poll();
  EXPECT_TRUE(u.restarted);
  EXPECT_EQ(u.lines, (std::vector<std::string>{"one", "two"}));
  // Cut in place (shorter than what was read).
  fs::resize_file(path, 4);
  u = f.Poll();
  EXPECT_TRUE(u.restarted);
  EXPECT_EQ(u.lines, std::vector<std::string>{"one"});
  fs::remove_all(dir);
}

TEST(MetricsFollower, RefusesWhatIsNoRegularFileWithoutBlocking) {
  const std::string dir = TempDir("fifo"), path = dir + "/metrics.jsonl";
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  MetricsFollower f(path);
  const MetricsFollower::Update u = f.Poll();  // no writer: opening it must not wait for one
  EXPECT_NE(u.error.find("not a regular file"), std::string::npos) << u.error;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mrta::studio
