// The fuzz suite's case runner: cases run in forked children (many per child, a new child
// after one dies) under a time and a memory limit, so that a crash, a hang or an
// unbounded allocation is counted (and reported with the input that caused it) instead of
// ending the suite. A case's body returns what it observed; the parent tallies the
// suite's counts, printed as one line:
//   fuzz inputs: cases 41234, accepted 3120, clear errors 38114, unclear errors 0, crashes 0, hangs 0,
//   data lost 0 (12.3 s)
#pragma once

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

namespace mrta::fuzz {

/// What a case observed (the child's exit status).
enum class Outcome : int {
  kAccepted = 0,    ///< the input was valid (and whatever it fed worked)
  kClearError = 1,  ///< refused with the expected one-line error naming the file or field
  kUnclear = 2,     ///< refused, but with another exception type or a message of another form
  kDataLost = 3,    ///< an output replaced, truncated or changed something it must not
};

class Suite {
 public:
  /// `batch`: cases queued before they run (1: each runs at once, in a child of its own,
  /// so that its body may capture by reference and change the process's state).
  Suite(std::string name, std::string dir, size_t batch)
      : m_name(std::move(name)), m_dir(std::move(dir)), m_batch(batch) {}
  ~Suite() { Flush(); }

  /// Queues a case: `body` runs in a child (at most `seconds` of wall time, 2 GB of
  /// address space); `input` is saved beside the suite's report when it fails, to
  /// reproduce it. Cases run when enough are queued, or at Flush().
  void Run(const std::string& label, const std::string& input, std::function<Outcome()> body, int seconds = 20) {
    m_queue.push_back({label, input, std::move(body), seconds});
    if (m_queue.size() >= m_batch) Flush();
  }

  /// Runs the queued cases: many per child, one after another, each reporting its
  /// outcome through a pipe as it ends; a child that dies is replaced, and the case it
  /// died in (the one after the last reported) is a crash or, by the alarm, a hang.
  void Flush() {
    size_t next = 0;
    while (next < m_queue.size()) {
      int fds[2];
      if (::pipe(fds) != 0) std::abort();
      std::fflush(stdout);
      std::fflush(stderr);
      const pid_t pid = ::fork();
      if (pid == 0) {
        ::close(fds[0]);
        rlimit memory{2048ul << 20, 2048ul << 20};
        ::setrlimit(RLIMIT_AS, &memory);
        for (size_t i = next; i < m_queue.size(); ++i) {
          ::alarm(static_cast<unsigned>(m_queue[i].seconds));
          char code = static_cast<char>(Outcome::kUnclear);
          try {
            code = static_cast<char>(m_queue[i].body());
          } catch (...) {
            code = static_cast<char>(Outcome::kUnclear);
          }
          if (::write(fds[1], &code, 1) != 1) ::_exit(99);
        }
        std::fflush(stdout);
        ::_exit(0);
      }
      ::close(fds[1]);
      char code;
      for (ssize_t n; (n = ::read(fds[0], &code, 1)) != 0;) {
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) break;
        Tally(next++, static_cast<Outcome>(code), "");
      }
      ::close(fds[0]);
      int status = 0;
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      if (next < m_queue.size() && WIFSIGNALED(status)) {
        const bool hang = WTERMSIG(status) == SIGALRM;
        Tally(next++, Outcome::kUnclear, hang ? "hang" : "crash (signal " + std::to_string(WTERMSIG(status)) + ")");
      } else if (next < m_queue.size()) {
        Tally(next++, Outcome::kUnclear, "the child exited early (status " + std::to_string(status) + ")");
      }
    }
    m_queue.clear();
  }

  /// Prints the counts; true if there were no unclear errors, crashes, hangs or lost data.
  bool Report() {
    Flush();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    std::printf(
        "fuzz %s: cases %d, accepted %d, clear errors %d, unclear errors %d, crashes %d, hangs %d, data lost %d (%.1f s)\n",
        m_name.c_str(), cases, accepted, clearErrors, unclear, crashes, hangs, dataLost, s);
    std::fflush(stdout);
    return unclear == 0 && crashes == 0 && hangs == 0 && dataLost == 0;
  }

  int cases = 0, accepted = 0, clearErrors = 0, unclear = 0, crashes = 0, hangs = 0, dataLost = 0;

 private:
  struct Case {
    std::string label, input;
    std::function<Outcome()> body;
    int seconds;
  };

  /// Counts case `i`; `death` is how its child died ("" if it reported).
  void Tally(size_t i, Outcome outcome, const std::string& death) {
    ++cases;
    std::string what = death;
    if (death == "hang") {
      ++hangs;
    } else if (!death.empty()) {
      ++crashes;
    } else {
      switch (outcome) {
        case Outcome::kAccepted: ++accepted; break;
        case Outcome::kClearError: ++clearErrors; break;
        case Outcome::kDataLost: ++dataLost, what = "data lost"; break;
        default: ++unclear, what = "an unclear error (another exception type, or not one line naming the input)";
      }
    }
    if (what.empty() || ++m_reported > 10) return;
    const std::string saved = m_dir + "/failed-" + m_name + "-" + std::to_string(cases) + ".input";
    std::ofstream(saved, std::ios::binary) << m_queue[i].input;
    std::printf("FAIL %s: %s: %s (input saved to %s)\n", m_name.c_str(), m_queue[i].label.c_str(), what.c_str(),
                saved.c_str());
  }

  std::string m_name, m_dir;
  size_t m_batch;
  std::vector<Case> m_queue;
  int m_reported = 0;
  std::chrono::steady_clock::time_point m_start = std::chrono::steady_clock::now();
};

/// True if `message` is one line that starts with `prefix` (a file name, a field).
inline bool OneLineNaming(const std::string& message, const std::string& prefix) {
  return message.find('\n') == std::string::npos && message.rfind(prefix, 0) == 0;
}

}  // namespace mrta::fuzz
