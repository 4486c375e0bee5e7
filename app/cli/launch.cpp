// Local ranks of a data-parallel run (launch.h).
#include "cli/launch.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace mrta::cli {

namespace {

constexpr int kMaxRanks = 256;
pid_t g_ranks[kMaxRanks];
int g_rankCount = 0;

extern "C" void ForwardSignal(int sig) {
  for (int i = 0; i < g_rankCount; ++i) {
    if (g_ranks[i] > 0) kill(g_ranks[i], sig);
  }
}

/// A port the kernel had free a moment ago, on the loopback interface.
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("--nproc: no socket for a free port");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    close(fd);
    throw std::runtime_error("--nproc: cannot find a free port on 127.0.0.1");
  }
  close(fd);
  return ntohs(a.sin_port);
}

}  // namespace

bool LaunchedRank() { return std::getenv("MRTA_LAUNCHED_RANK") != nullptr; }

int LaunchLocalRanks(int nproc) {
  if (nproc < 1 || nproc > kMaxRanks) throw std::invalid_argument("--nproc must be in [1, " + std::to_string(kMaxRanks) + "]");
  // This process's own command line, run again in each rank.
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  for (size_t at = 0; at < all.size();) {
    const size_t end = all.find('\0', at);
    args.push_back(all.substr(at, end - at));
    at = end == std::string::npos ? all.size() : end + 1;
  }
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string port = std::getenv("MASTER_PORT") ? std::getenv("MASTER_PORT") : std::to_string(FreePort());

  std::fflush(nullptr);
  for (int r = 0; r < nproc; ++r) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("--nproc: fork failed");
    if (pid == 0) {
      setenv("RANK", std::to_string(r).c_str(), 1);
      setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      setenv("WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("LOCAL_WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("MASTER_ADDR", "127.0.0.1", 1);
      setenv("MASTER_PORT", port.c_str(), 1);
      setenv("MRTA_LAUNCHED_RANK", "1", 1);
      execv("/proc/self/exe", argv.data());
      std::_Exit(127);
    }
    g_ranks[g_rankCount++] = pid;
  }
  // Ctrl-C reaches the ranks through the terminal's process group; a signal sent to this
  // process alone is passed on, and each rank stops at the next step boundary.
  signal(SIGINT, ForwardSignal);
  signal(SIGTERM, ForwardSignal);
  int code = 0;
  // After a rank fails, the others get kGraceS to end on their own (their messages name
  // the lost rank), then are killed: a rank still waiting to meet it would wait out the
  // whole timeout.
  constexpr double kGraceS = 10;
  double sinceFailure = -1;
  for (int left = nproc; left > 0;) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (pid == 0) {
      usleep(50000);
      if (sinceFailure >= 0 && (sinceFailure += 0.05) > kGraceS) {
        std::fprintf(stderr, "mrta train: ending the ranks still running %.0f s after a rank failed\n", kGraceS);
        ForwardSignal(SIGKILL);
        sinceFailure = -1e9;  // once
      }
      continue;
    }
    int rank = -1;
    for (int i = 0; i < g_rankCount; ++i) {
      if (g_ranks[i] == pid) rank = i, g_ranks[i] = 0;
    }
    if (rank < 0) continue;
    --left;
    int failed = 0;
    if (WIFSIGNALED(status)) {
      failed = 128 + WTERMSIG(status);
      std::fprintf(stderr, "mrta train: rank %d of %d was killed by signal %d\n", rank, nproc, WTERMSIG(status));
    } else if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
      failed = WEXITSTATUS(status);
      std::fprintf(stderr, "mrta train: rank %d of %d exited with code %d\n", rank, nproc, failed);
    }
    if (failed && code == 0) {
      code = failed;
      sinceFailure = 0;
    }
  }
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  return code;
}

}  // namespace mrta::cli
