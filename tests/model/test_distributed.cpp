// Data-parallel `mrta train` on c10d's Gloo, end to end on loopback (docs/training.md#many-machines):
// 2 ranks against 1 (the weights to float tolerance; the trainer itself checks after every
// epoch that the ranks hold identical bits), across a baseline replacement and a resume
// with another world size; a rank killed with -9; SIGINT on one rank; bad launches.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "communicator.h"
#include "mrta/infer/weights.h"
#include "mrta/train/metrics.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kMrta = std::string(MRTA_BIN_DIR) + "/mrta";

// A small CAM run: 20 tasks, 4 UAVs, 4 steps of 8 missions per epoch.
const std::string kSmall =
    " --set model.robots=4 --set tasks_min=20 --set tasks_max=20 --set robots_min=4 --set robots_max=4"
    " --set batch=8 --set instances_per_epoch=32 --set baseline_instances=24 --set validation_instances=24"
    " --set threads=1 --set dist_timeout=30";
// Slower steps (a kill or a signal lands mid-run): 60 tasks, 6 UAVs, 16 missions.
const std::string kSlow =
    " --set model.robots=6 --set tasks_min=60 --set tasks_max=60 --set robots_min=6 --set robots_max=6"
    " --set batch=16 --set instances_per_epoch=96 --set baseline_instances=32 --set validation_instances=32"
    " --set threads=1 --set epochs=4 --set dist_timeout=30";

/// This process's scratch directory (removed when the tests end, with the runs' logs).
fs::path Scratch() { return fs::temp_directory_path() / ("mrta-dist-" + std::to_string(getpid())); }

struct RemoveScratch : testing::Environment {
  void TearDown() override { fs::remove_all(Scratch()); }
};
const testing::Environment* const kRemoveScratch = testing::AddGlobalTestEnvironment(new RemoveScratch);

std::string Fresh(const std::string& name) {
  const std::string dir = (Scratch() / name).string();
  fs::remove_all(dir);
  fs::create_directories(Scratch());
  return dir;
}

/// Runs `args` through the shell (output to `log`); returns the exit code.
int Mrta(const std::string& args, const std::string& log) {
  const int status = std::system((kMrta + " " + args + " > " + log + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Starts `args` in the background (output to `log`); returns the process id.
pid_t Start(const std::string& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + kMrta + " " + args + " > " + log + " 2>&1").c_str(), nullptr);
    _exit(127);
  }
  return pid;
}

/// Waits for `pid`; its exit code (128 + signal when killed), -2 after `limitS`.
int Wait(pid_t pid, double limitS) {
  const auto t0 = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - t0).count() < limitS) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -2;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The launcher's rank `rank` (a child whose environment says RANK=rank), or -1.
pid_t RankOf(pid_t launcher, int rank) {
  std::istringstream children(Slurp("/proc/" + std::to_string(launcher) + "/task/" + std::to_string(launcher) + "/children"));
  const std::string entry = std::string("\0RANK=", 6) + std::to_string(rank) + '\0';
  for (pid_t child; children >> child;) {
    if ((std::string(1, '\0') + Slurp("/proc/" + std::to_string(child) + "/environ")).find(entry) != std::string::npos) {
      return child;
    }
  }
  return -1;
}

int Count(const std::string& dir, bool steps);

pid_t RankOf(pid_t launcher, int rank);

/// A slow 2-rank run in `dir` whose rank 1 gets `signal` once `steps` steps are logged:
/// the launcher's id (-1 when rank 1 could not be signalled).
pid_t SignalSlowRun(const std::string& dir, int steps, int signal) {
  const pid_t launcher = Start("train --nproc 2 --out " + dir + kSlow, dir + ".log");
  const auto t0 = Clock::now();
  while (Count(dir, true) < steps && std::chrono::duration<double>(Clock::now() - t0).count() < 120) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const pid_t one = RankOf(launcher, 1);
  return one > 0 && kill(one, signal) == 0 ? launcher : -1;
}

/// Lines of `type` in a run's metrics.
int Count(const std::string& dir, bool steps) {
  int n = 0;
  for (const mrta::train::Metric& m : mrta::train::ReadMetricsFile(dir + "/metrics.jsonl")) n += m.IsStep() == steps;
  return n;
}

/// The largest difference between two weight files' values, per tensor relative to its largest value.
/// Tensors whose name matches the regular expression `skip` (when not empty) are left out.
double Difference(const std::string& a, const std::string& b, const std::string& skip = "") {
  const mrta::infer::WeightFile x = mrta::infer::WeightFile::Read(a), y = mrta::infer::WeightFile::Read(b);
  double worst = 0;
  std::string where;
  for (const auto& [name, t] : x.tensors) {
    if (!skip.empty() && std::regex_search(name, std::regex(skip))) continue;
    // Per tensor, relative to its largest value.
    const mrta::infer::Tensor& u = y.Get(name);
    EXPECT_EQ(t.data.size(), u.data.size()) << name;
    double diff = 0, scale = 1e-30;
    for (size_t i = 0; i < t.data.size() && i < u.data.size(); ++i) {
      diff = std::max(diff, std::fabs(double(t.data[i]) - u.data[i]));
      scale = std::max(scale, std::fabs(double(t.data[i])));
    }
    if (diff / scale > worst) worst = diff / scale, where = name;
  }
  std::printf("  (largest in %s)\n", where.c_str());
  return worst;
}

/// 1 rank, then 2 ranks, the same run: the same weights to float tolerance; the same
/// epoch decisions (a baseline replacement: warm-up ends with one).
void ExpectSameRun(const std::string& name, const std::string& settings, const std::string& skip = "") {
  const std::string one = Fresh(name + "-1"), two = Fresh(name + "-2");
  ASSERT_EQ(Mrta("train --out " + one + settings, one + ".log"), 0) << Slurp(one + ".log");
  ASSERT_EQ(Mrta("train --nproc 2 --out " + two + settings, two + ".log"), 0) << Slurp(two + ".log");
  const double diff = Difference(one + "/policy-last.bin", two + "/policy-last.bin", skip);
  std::printf("%s: 2 ranks vs 1, largest relative weight difference %.3g\n", name.c_str(), diff);
  EXPECT_LT(diff, 1e-4);
  const auto a = mrta::train::ReadMetricsFile(one + "/metrics.jsonl"), b = mrta::train::ReadMetricsFile(two + "/metrics.jsonl");
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].IsStep()) {
      EXPECT_NEAR(a[i].step.cost, b[i].step.cost, 1e-6) << name << " line " << i;
      EXPECT_EQ(b[i].step.worldSize, 2);
      continue;
    }
    EXPECT_EQ(a[i].epoch.baselineReplaced, b[i].epoch.baselineReplaced) << i;
    EXPECT_EQ(a[i].epoch.policyBest, b[i].epoch.policyBest) << i;
    EXPECT_NEAR(a[i].epoch.validationCost, b[i].epoch.validationCost, 1e-3) << i;
    EXPECT_EQ(b[i].epoch.worldSize, 2);
  }
  fs::remove_all(one), fs::remove_all(two);
}

TEST(Distributed, TwoRanksGiveTheOneRankWeights) { ExpectSameRun("cam", kSmall + " --set epochs=2"); }

TEST(Distributed, WarmupReplacementAndLeaveOneOut) {
  ExpectSameRun("warmup", kSmall + " --set epochs=2 --set warmup=1");
  ExpectSameRun("loo", kSmall + " --set epochs=1 --set samples=4");
}

TEST(Distributed, AmBatchNormalisationOverEveryRank) {
  // The feed-forward's output bias is followed by batch normalisation, which removes any
  // shift: its gradient is rounding noise that Adam scales to full steps, on 1 rank as on
  // 2. It is left out of the comparison, with the running mean of that normalisation
  // (which follows the bias); the missions' costs must still agree.
  ExpectSameRun("am", kSmall + " --set epochs=1 --set model.model=am --set model.embed=32 --set model.layers=2"
                               " --set model.feed_forward=64", "ff2\\.bias|bn2\\.running_mean");
}

TEST(Distributed, ImitationShardsLikeOneProcess) {
  ExpectSameRun("imitate", kSmall + " --set epochs=1 --set imitate=slack --set imitate_fly=policy");
}

TEST(Distributed, RecipeStagesOnTwoRanks) {
  // A stage reads the one before's policy, which rank 0 alone writes.
  const std::string dir = Fresh("recipe"), one = dir + "/one", two = dir + "/two";
  fs::create_directories(dir);
  std::ofstream(dir + "/r.recipe") << "[common]\nmodel.robots=4\ntasks_min=20\ntasks_max=20\nrobots_min=4\nrobots_max=4\n"
                                      "batch=8\ninstances_per_epoch=16\nbaseline_instances=16\nvalidation_instances=16\n"
                                      "threads=1\n[stage clone]\nimitate=slack\nepochs=1\n"
                                      "[stage reinforce]\ninit=@clone\nepochs=1\n";
  ASSERT_EQ(Mrta("train --recipe " + dir + "/r.recipe --out " + one, dir + "/one.log"), 0) << Slurp(dir + "/one.log");
  ASSERT_EQ(Mrta("train --nproc 2 --recipe " + dir + "/r.recipe --out " + two, dir + "/two.log"), 0) << Slurp(dir + "/two.log");
  EXPECT_LT(Difference(one + "/policy.bin", two + "/policy.bin"), 1e-4);
  fs::remove_all(dir);
}

TEST(Distributed, ResumeWithAnotherWorldSize) {
  // Epoch 0 on 2 ranks, epoch 1 on 1: the straight 1-rank run's weights.
  const std::string straight = Fresh("straight"), split = Fresh("split");
  ASSERT_EQ(Mrta("train --out " + straight + kSmall + " --set epochs=2", straight + ".log"), 0) << Slurp(straight + ".log");
  ASSERT_EQ(Mrta("train --nproc 2 --out " + split + kSmall + " --set epochs=1", split + ".log"), 0) << Slurp(split + ".log");
  ASSERT_EQ(Mrta("train --resume " + split + " --set epochs=2", split + ".log"), 0) << Slurp(split + ".log");
  const double diff = Difference(straight + "/policy-last.bin", split + "/policy-last.bin");
  std::printf("resume 2 ranks -> 1: largest relative weight difference %.3g\n", diff);
  EXPECT_LT(diff, 1e-4);
  // And back to 2 ranks for a third epoch.
  ASSERT_EQ(Mrta("train --nproc 2 --resume " + split + " --set epochs=3", split + ".log"), 0) << Slurp(split + ".log");
  EXPECT_EQ(Count(split, false), 3);
  fs::remove_all(straight), fs::remove_all(split);
}

TEST(Distributed, KilledRankEndsTheOthersAndResumeContinues) {
  const std::string dir = Fresh("kill");
  const pid_t launcher = SignalSlowRun(dir, 2, SIGKILL);
  ASSERT_GT(launcher, 0);
  const auto killed = Clock::now();
  const int code = Wait(launcher, 60);
  const double took = std::chrono::duration<double>(Clock::now() - killed).count();
  const std::string log = Slurp(dir + ".log");
  std::printf("killed rank 1: the launcher ended after %.2f s (timeout 30 s)\n", took);
  EXPECT_NE(code, 0);
  EXPECT_NE(code, -2) << "the ranks hung";
  EXPECT_LT(took, 30.0);
  EXPECT_NE(log.find("lost rank 1 of 2"), std::string::npos) << log;
  EXPECT_NE(log.find("rank 1 of 2 was killed by signal 9"), std::string::npos) << log;
  // The last complete checkpoint is there: resume (on 1 rank) continues to the end.
  ASSERT_EQ(Mrta("train --resume " + dir, dir + ".resume.log"), 0) << Slurp(dir + ".resume.log");
  EXPECT_EQ(Count(dir, false), 4);
  fs::remove_all(dir);
}

TEST(Distributed, SigintOnOneRankStopsBothWithOneCheckpoint) {
  const std::string dir = Fresh("sigint");
  const pid_t launcher = SignalSlowRun(dir, 1, SIGINT);
  ASSERT_GT(launcher, 0);
  EXPECT_EQ(Wait(launcher, 60), 0) << Slurp(dir + ".log");
  const std::string log = Slurp(dir + ".log");
  EXPECT_NE(log.find("interrupted"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir + "/checkpoint.bin"));
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().filename().string().find("checkpoint") == 0;
  EXPECT_EQ(files, 1);
  const int stepsAtStop = Count(dir, true);
  EXPECT_LT(stepsAtStop, 4 * 6);
  ASSERT_EQ(Mrta("train --nproc 2 --resume " + dir, dir + ".resume.log"), 0) << Slurp(dir + ".resume.log");
  EXPECT_EQ(Count(dir, true), 4 * 6);
  EXPECT_EQ(Count(dir, false), 4);
  fs::remove_all(dir);
}

/// A rank started by hand with these variables: one line on stderr, a failure, quickly.
void ExpectBadLaunch(const std::string& env, const std::string& message) {
  const std::string dir = Fresh("bad");
  const auto t0 = Clock::now();
  const int status = std::system((env + " " + kMrta + " train --out " + dir + kSmall + " --set dist_timeout=3 > " + dir +
                                  ".log 2>&1").c_str());
  const double took = std::chrono::duration<double>(Clock::now() - t0).count();
  const std::string log = Slurp(dir + ".log");
  EXPECT_NE(WEXITSTATUS(status), 0) << env;
  EXPECT_LT(took, 20.0) << env;
  EXPECT_NE(log.find(message), std::string::npos) << env << ": " << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << env << ": " << log;
  fs::remove_all(dir);
}

TEST(Distributed, BadLaunchesSayWhatIsWrong) {
  ExpectBadLaunch("RANK=0", "RANK is set without WORLD_SIZE");
  ExpectBadLaunch("RANK=2 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1", "is not below WORLD_SIZE");
  ExpectBadLaunch("RANK=0 WORLD_SIZE=2", "needs MASTER_ADDR");
  // A port in use (held here) for rank 0's store; a master nobody serves for rank 1.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(listen(fd, 1), 0);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  const std::string port = std::to_string(ntohs(a.sin_port));
  ExpectBadLaunch("RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + port, "could not join at 127.0.0.1:" + port);
  close(fd);
  ExpectBadLaunch("RANK=1 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + port, "could not join at 127.0.0.1:" + port);
}

TEST(Rendezvous, SlurmFirstHostAndShards) {
  using mrta::train::FirstSlurmHost;
  EXPECT_EQ(FirstSlurmHost("node[03-05,9],gpu1"), "node03");
  EXPECT_EQ(FirstSlurmHost("gpu1,node[03-05]"), "gpu1");
  EXPECT_EQ(FirstSlurmHost("a[7]"), "a7");
  EXPECT_EQ(FirstSlurmHost("solo"), "solo");
  // Shards: contiguous, in order, sizes within one, every item once.
  for (int n : {1, 7, 100}) {
    for (int w : {1, 2, 3, 8}) {
      int next = 0;
      for (int r = 0; r < w; ++r) {
        const mrta::train::Shard s = mrta::train::ShardOf(n, w, r);
        EXPECT_EQ(s.begin, next);
        EXPECT_LE(std::abs(s.size() - n / w), 1);
        next = s.end;
      }
      EXPECT_EQ(next, n);
    }
  }
}

TEST(Rendezvous, FromTheEnvironment) {
  for (const char* v : {"RANK", "WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT", "SLURM_PROCID", "SLURM_NTASKS",
                        "SLURM_JOB_NODELIST", "MRTA_FILE_STORE", "LOCAL_WORLD_SIZE", "SLURM_NTASKS_PER_NODE"}) {
    unsetenv(v);
  }
  EXPECT_FALSE(mrta::train::RendezvousFromEnvironment());
  setenv("SLURM_PROCID", "2", 1), setenv("SLURM_NTASKS", "4", 1), setenv("SLURM_JOB_NODELIST", "n[1-2]", 1);
  const auto slurm = mrta::train::RendezvousFromEnvironment();
  ASSERT_TRUE(slurm);
  EXPECT_EQ(slurm->rank, 2);
  EXPECT_EQ(slurm->worldSize, 4);
  EXPECT_EQ(slurm->masterAddr, "n1");
  EXPECT_EQ(slurm->masterPort, 29500);
  EXPECT_EQ(slurm->source, "slurm");
  // torchrun's variables win over Slurm's; WORLD_SIZE=1 is one process.
  setenv("RANK", "0", 1), setenv("WORLD_SIZE", "1", 1);
  EXPECT_FALSE(mrta::train::RendezvousFromEnvironment());
  setenv("WORLD_SIZE", "x", 1);
  EXPECT_THROW(mrta::train::RendezvousFromEnvironment(), std::invalid_argument);
  for (const char* v : {"RANK", "WORLD_SIZE", "SLURM_PROCID", "SLURM_NTASKS", "SLURM_JOB_NODELIST"}) unsetenv(v);
}

}  // namespace
