// mrta bench startup: whole-process wall time of `mrta` commands, run repeatedly as a user
// runs them (fork + exec + wait), to show that only the training commands load LibTorch.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli_options.h"

extern char** environ;

namespace mrta::cli {

namespace {

using Clock = std::chrono::steady_clock;

/// Runs `argv` to its end with stdout and stderr to /dev/null; returns the wall time in ms.
double RunOnce(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const auto start = Clock::now();
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw std::runtime_error(argv[0] + ": cannot start: " + std::strerror(spawned));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string line;
    for (const std::string& a : argv) line += (line.empty() ? "" : " ") + a;
    throw std::runtime_error("`" + line + "` failed (status " + std::to_string(status) + ")");
  }
  return ms;
}

void BenchStartup(int repeats) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mrta-bench-startup-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string scenario = (dir / "one.json").string(), weights = (dir / "cam.bin").string();
  RunOnce({self, "gen", "-g", "paper", "-n", "200", "-r", "20", "-c", "1", "-s", "1", "-o", scenario});
  struct Case {
    const char* what;
    std::vector<std::string> argv;
  };
  const std::vector<Case> cases = {
      {"mrta --help", {self, "--help"}},
      {"mrta gen (1 scenario, 200 tasks)", {self, "gen", "-g", "paper", "-n", "200", "-c", "1", "-o", (dir / "g.json").string()}},
      {"mrta eval -p edf (1 scenario, 200 tasks)", {self, "eval", "-p", "edf", "-d", scenario}},
      {"mrta init --model cam (loads LibTorch)", {self, "init", "--model", "cam", "-o", weights}},
      {"mrta eval -p cam:FILE (1 scenario)", {self, "eval", "-p", "cam:" + weights, "-d", scenario}},
  };
  std::printf("mrta bench startup: whole-process wall time, median (p90) of %d runs, ms\n", repeats);
  for (const Case& c : cases) {
    std::vector<double> ms;
    for (int i = 0; i < repeats; ++i) ms.push_back(RunOnce(c.argv));
    std::sort(ms.begin(), ms.end());
    const double median = ms[ms.size() / 2], p90 = ms[std::min(ms.size() - 1, ms.size() * 9 / 10)];
    std::printf("  %-45s %9.1f  (%.1f)\n", c.what, median, p90);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

void RegisterBenchStartup(CLI::App& bench) {
  auto repeats = std::make_shared<int>(21);
  CLI::App* cmd = bench.add_subcommand("startup", "Whole-process start-up: mrta commands run repeatedly, wall time");
  cmd->add_option("--repeats", *repeats, "runs per command (the median is reported)")
      ->check(mrta::app::Within(1, 10000))
      ->capture_default_str();
  cmd->callback([repeats]() { BenchStartup(*repeats); });
}

}  // namespace mrta::cli
