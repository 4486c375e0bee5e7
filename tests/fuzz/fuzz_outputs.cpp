// The fuzz suite's special paths, in a temporary directory (never a real /dev node):
// every writer of the project (sim::WriteFileAtomic, and through it scenario files and
// weight files) onto a regular file with an unusual mode, a symlink (a chain, a dangling
// one), a FIFO with and without a reader, a character device made here (root only), a
// directory, "-", a missing directory; the readers on a FIFO without a writer, a device,
// a sparse 5 GB file and a directory; stale temporary files; SameFile; run locks between
// processes. Each case checks what must hold afterwards: a lost property (a link
// replaced by a file, a FIFO by a file, a mode reset, content not what was written) is
// "data lost".
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "harness.h"
#include "mrta/infer/weights.h"
#include "mrta/io/scenario_io.h"
#include "mrta/io/trace_io.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"
#include "mrta/train/run_lock.h"

namespace mrta::fuzz {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string Slurp(const std::string& path) {
  try {
    return sim::ReadWholeFile(path);
  } catch (const std::exception&) {
    return "<unreadable>";
  }
}

mode_t ModeOf(const std::string& path, bool follow = false) {
  struct stat st {};
  if ((follow ? ::stat(path.c_str(), &st) : ::lstat(path.c_str(), &st)) != 0) return 0;
  return st.st_mode;
}

/// A writer under test: writes `content` to `path` its own way (what is written may be
/// re-encoded: `expected` is what the file must then hold).
struct Writer {
  const char* name;
  std::function<void(const std::string& path, const std::string& content)> write;
  std::function<std::string(const std::string& content)> expected;
};

std::vector<Writer> Writers() {
  sim::GeneratorSpec spec;
  spec.tasks = 5;
  spec.count = 1;
  const sim::Scenario scenario = sim::Generate(spec)[0];
  infer::WeightFile weights;
  for (const infer::TensorSpec& s : infer::ArchitectureTensors(weights.config)) {
    weights.tensors[s.name].shape = s.shape;
    weights.tensors[s.name].data.assign(static_cast<size_t>(weights.tensors[s.name].Size()), 0.25f);
  }
  const std::string scenarioText = io::ScenarioToJson(scenario) + "\n";
  const std::string weightBytes = weights.Serialize();
  return {
      {"WriteFileAtomic", [](const std::string& p, const std::string& c) { sim::WriteFileAtomic(p, c); },
       [](const std::string& c) { return c; }},
      {"SaveScenarios", [scenario](const std::string& p, const std::string&) { io::SaveScenarios(p, {scenario}); },
       [scenarioText](const std::string&) { return scenarioText; }},
      {"WeightFile::Write", [weights](const std::string& p, const std::string&) { weights.Write(p); },
       [weightBytes](const std::string&) { return weightBytes; }},
  };
}

/// Runs `write` and sorts out the result: a std::runtime_error naming `path` is a clear
/// error; anything else thrown is unclear.
Outcome Try(const std::function<void()>& write, const std::string& path, bool* threw) {
  *threw = false;
  try {
    write();
  } catch (const std::runtime_error& e) {
    *threw = true;
    return OneLineNaming(e.what(), path) ? Outcome::kClearError : Outcome::kUnclear;
  }
  return Outcome::kAccepted;
}

void Outputs(Suite& suite, const std::string& dir) {
  const bool root = ::geteuid() == 0;
  int n = 0;
  for (const Writer& w : Writers()) {
    for (const std::string& content : {std::string(), std::string("x"), std::string(70000, 'y')}) {
      const std::string expected = w.expected(content);
      const std::string label = std::string(w.name) + " (" + std::to_string(content.size()) + " bytes)";
      const std::string base = dir + "/o" + std::to_string(n++);

      // A regular file of mode 0640 keeps its mode.
      suite.Run(label + " onto a 0640 file", base, [&] {
        const std::string f = base + ".file";
        sim::WriteFileAtomic(f, "old");
        ::chmod(f.c_str(), 0640);
        w.write(f, content);
        return (ModeOf(f) & 07777) == 0640 && S_ISREG(ModeOf(f)) && Slurp(f) == expected ? Outcome::kAccepted
                                                                                            : Outcome::kDataLost;
      });
      // A symlink (relative), a chain of two (one absolute), a dangling one.
      suite.Run(label + " through symlinks", base, [&] {
        const std::string target = base + ".target", link = base + ".link", chain = base + ".chain";
        sim::WriteFileAtomic(target, "old");
        ::chmod(target.c_str(), 0600);
        fs::create_symlink(fs::path(target).filename(), link);
        fs::create_symlink(link, chain);
        w.write(chain, content);
        const bool ok = S_ISLNK(ModeOf(link)) && S_ISLNK(ModeOf(chain)) && S_ISREG(ModeOf(target)) &&
                        (ModeOf(target) & 07777) == 0600 && Slurp(target) == expected;
        const std::string dangling = base + ".dangling", missing = base + ".missing";
        fs::create_symlink(fs::path(missing).filename(), dangling);
        w.write(dangling, content);
        return ok && S_ISLNK(ModeOf(dangling)) && Slurp(missing) == expected ? Outcome::kAccepted : Outcome::kDataLost;
      });
      // A FIFO with a reader gets the bytes and stays a FIFO; without one, a clear error at once.
      suite.Run(label + " into a FIFO", base, [&] {
        const std::string fifo = base + ".fifo";
        ::mkfifo(fifo.c_str(), 0600);
        std::string got;
        std::thread reader([&] { got = Slurp(fifo); });
        for (int i = 0; i < 200; ++i) {  // the reader opens the FIFO first
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
          bool threw = false;
          if (Try([&] { w.write(fifo, content); }, fifo, &threw) == Outcome::kAccepted) break;
        }
        reader.join();
        if (!S_ISFIFO(ModeOf(fifo)) || got != expected) return Outcome::kDataLost;
        const auto t0 = Clock::now();
        bool threw = false;
        const Outcome o = Try([&] { w.write(fifo, content); }, fifo, &threw);
        const bool quick = Clock::now() - t0 < std::chrono::seconds(2);
        if (!S_ISFIFO(ModeOf(fifo))) return Outcome::kDataLost;
        return threw && quick && o == Outcome::kClearError ? Outcome::kAccepted : Outcome::kUnclear;
      });
      // A character device made here (/dev/null's numbers) stays a device.
      if (root) {
        suite.Run(label + " onto a device node", base, [&] {
          const std::string dev = base + ".null";
          if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) return Outcome::kAccepted;
          w.write(dev, content);
          return S_ISCHR(ModeOf(dev)) ? Outcome::kAccepted : Outcome::kDataLost;
        });
      }
      // A directory and a missing directory: clear errors, the directory intact.
      suite.Run(label + " onto a directory", base, [&] {
        const std::string d = base + ".dir";
        fs::create_directories(d + "/inside");
        bool threw = false;
        const Outcome a = Try([&] { w.write(d, content); }, d, &threw);
        if (!fs::is_directory(d + "/inside")) return Outcome::kDataLost;
        const std::string missing = base + ".nodir/x";
        const Outcome b = Try([&] { w.write(missing, content); }, missing, &threw);
        return a == Outcome::kClearError && b == Outcome::kClearError ? Outcome::kClearError : Outcome::kUnclear;
      });
    }
  }
  // "-" is standard output.
  suite.Run("WriteFileAtomic to -", "-", [&] {
    int fds[2];
    if (::pipe(fds) != 0) return Outcome::kUnclear;
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[1]);
    sim::WriteFileAtomic("-", "to stdout\n");
    ::close(STDOUT_FILENO);
    char buf[64] = {0};
    const ssize_t got = ::read(fds[0], buf, sizeof buf - 1);
    return got > 0 && std::string(buf) == "to stdout\n" ? Outcome::kAccepted : Outcome::kDataLost;
  });
}

void Readers(Suite& suite, const std::string& dir) {
  // A FIFO without a writer: an error after the idle timeout, never a wait for ever.
  suite.Run("read a FIFO without a writer", "", [&] {
    const std::string fifo = dir + "/in.fifo";
    ::mkfifo(fifo.c_str(), 0600);
    const auto t0 = Clock::now();
    try {
      sim::ReadWholeFile(fifo, {sim::kMaxDataFileBytes, sim::Pipes::kRead, "dataset", 300});
    } catch (const std::runtime_error& e) {
      return OneLineNaming(e.what(), fifo) && Clock::now() - t0 < std::chrono::seconds(3) ? Outcome::kClearError
                                                                                          : Outcome::kUnclear;
    }
    return Outcome::kUnclear;
  });
  // A weight file must be a regular file: a FIFO is refused at once.
  suite.Run("read weights from a FIFO", "", [&] {
    const std::string fifo = dir + "/w.fifo";
    ::mkfifo(fifo.c_str(), 0600);
    try {
      infer::WeightFile::Read(fifo);
    } catch (const infer::WeightError& e) {
      return OneLineNaming(e.what(), fifo) ? Outcome::kClearError : Outcome::kUnclear;
    }
    return Outcome::kUnclear;
  });
  // A FIFO whose writer comes later is read to its end.
  suite.Run("read a FIFO whose writer comes later", "", [&] {
    const std::string fifo = dir + "/late.fifo";
    ::mkfifo(fifo.c_str(), 0600);
    std::thread writer([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      sim::WriteFileAtomic(fifo, "late data");
    });
    const std::string got = sim::ReadWholeFile(fifo);
    writer.join();
    return got == "late data" ? Outcome::kAccepted : Outcome::kDataLost;
  });
  // A device (/dev/zero's numbers, made here), a sparse 5 GB file, a directory: refused
  // before anything is read.
  if (::geteuid() == 0) {
    suite.Run("read a device", "", [&] {
      const std::string zero = dir + "/zero";
      if (::mknod(zero.c_str(), S_IFCHR | 0666, makedev(1, 5)) != 0) return Outcome::kClearError;
      try {
        io::LoadScenarios(zero);
      } catch (const io::InputError& e) {
        return OneLineNaming(e.what(), zero) ? Outcome::kClearError : Outcome::kUnclear;
      }
      return Outcome::kUnclear;
    });
  }
  suite.Run("read a sparse 5 GB file", "", [&] {
    const std::string big = dir + "/big.jsonl";
    const int fd = ::open(big.c_str(), O_WRONLY | O_CREAT, 0600);
    const bool made = fd >= 0 && ::ftruncate(fd, 5000000000LL) == 0;
    if (fd >= 0) ::close(fd);
    if (!made) return Outcome::kClearError;
    const auto t0 = Clock::now();
    try {
      io::LoadScenarios(big);
    } catch (const io::InputError& e) {
      fs::remove(big);
      return OneLineNaming(e.what(), big) && Clock::now() - t0 < std::chrono::seconds(1) ? Outcome::kClearError
                                                                                         : Outcome::kUnclear;
    }
    return Outcome::kUnclear;
  });
  suite.Run("read a directory", "", [&] {
    try {
      io::LoadTrace(dir);
    } catch (const io::InputError& e) {
      return OneLineNaming(e.what(), dir) ? Outcome::kClearError : Outcome::kUnclear;
    }
    return Outcome::kUnclear;
  });
}

void Housekeeping(Suite& suite, const std::string& dir) {
  // Stale temporary files: a dead process's go; this process's, a live one's and other
  // names stay.
  suite.Run("remove stale temporary files", "", [&] {
    const std::string d = dir + "/stale";
    fs::create_directories(d);
    const pid_t dead = ::fork();
    if (dead == 0) ::_exit(0);
    while (::waitpid(dead, nullptr, 0) < 0 && errno == EINTR) {
    }
    const std::string self = std::to_string(::getpid());
    for (const std::string& name : {"checkpoint.bin.tmp" + std::to_string(dead), "metrics.jsonl.tmp" + self,
                                    std::string("policy-best.bin.tmp1"), std::string("notes.tmp"),
                                    std::string("a.tmpx12")}) {
      sim::WriteFileAtomic(d + "/" + name, "x");
    }
    const int removed = sim::RemoveStaleTempFiles(d);
    const bool ok = removed == 1 && !fs::exists(d + "/checkpoint.bin.tmp" + std::to_string(dead)) &&
                    fs::exists(d + "/metrics.jsonl.tmp" + self) && fs::exists(d + "/policy-best.bin.tmp1") &&
                    fs::exists(d + "/notes.tmp") && fs::exists(d + "/a.tmpx12");
    return ok ? Outcome::kAccepted : Outcome::kDataLost;
  });
  // SameFile: through a symlink and a hard link, not between different files or for a FIFO.
  suite.Run("SameFile", "", [&] {
    const std::string a = dir + "/same.a", b = dir + "/same.b", link = dir + "/same.link", hard = dir + "/same.hard";
    sim::WriteFileAtomic(a, "a");
    sim::WriteFileAtomic(b, "a");
    fs::create_symlink(a, link);
    fs::create_hard_link(a, hard);
    const std::string fifo = dir + "/same.fifo";
    ::mkfifo(fifo.c_str(), 0600);
    const bool ok = sim::SameFile(a, link) && sim::SameFile(link, hard) && !sim::SameFile(a, b) &&
                    !sim::SameFile(fifo, fifo) && !sim::SameFile(a, dir + "/none");
    return ok ? Outcome::kAccepted : Outcome::kUnclear;
  });
  // A run lock: a second holder (this process or another) is refused with the holder's
  // PID; a killed holder frees it.
  suite.Run("run locks", "", [&] {
    const std::string d = dir + "/run";
    fs::create_directories(d);
    int pipeFds[2];
    if (::pipe(pipeFds) != 0) return Outcome::kUnclear;
    const pid_t holder = ::fork();
    if (holder == 0) {
      train::RunLock lock(d);
      const char ready = 1;
      (void)!::write(pipeFds[1], &ready, 1);
      ::pause();
      ::_exit(0);
    }
    char ready = 0;
    (void)!::read(pipeFds[0], &ready, 1);
    bool refused = false;
    try {
      train::RunLock second(d);
    } catch (const std::runtime_error& e) {
      refused = std::string(e.what()).find("PID " + std::to_string(holder)) != std::string::npos;
    }
    ::kill(holder, SIGKILL);
    while (::waitpid(holder, nullptr, 0) < 0 && errno == EINTR) {
    }
    bool freed = true, sameProcess = false;
    try {
      train::RunLock mine(d);
      try {
        train::RunLock again(d);
      } catch (const std::runtime_error& e) {
        sameProcess = std::string(e.what()).find("PID " + std::to_string(::getpid())) != std::string::npos;
      }
    } catch (const std::exception&) {
      freed = false;
    }
    return refused && freed && sameProcess ? Outcome::kAccepted : Outcome::kUnclear;
  });
}

}  // namespace
}  // namespace mrta::fuzz

int main() {
  using namespace mrta::fuzz;
  const std::string dir = (fs::temp_directory_path() / ("mrta-fuzz-outputs-" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  Suite suite("outputs", dir, 1);  // each case at once, in a child of its own
  Outputs(suite, dir);
  Readers(suite, dir);
  Housekeeping(suite, dir);
  const bool ok = suite.Report();
  std::error_code ec;
  if (ok) fs::remove_all(dir, ec);
  return ok ? 0 : 1;
}
