#include "mrta/sim/files.h"

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace mrta::sim {

namespace {

/// Closes a descriptor at the end of its scope.
struct Fd {
  int fd = -1;
  explicit Fd(int f) : fd(f) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

[[noreturn]] void Fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error(path + ": " + problem);
}

std::string Errno() { return std::strerror(errno); }

/// "a FIFO", "a character device", ... for messages.
const char* KindOf(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO or pipe";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a file";
}

/// "1.5 GB", "16 MB", "312 bytes": sizes in messages.
std::string Size(uint64_t bytes) {
  char buf[32];
  if (bytes >= 1000 * 1000 * 1000) {
    std::snprintf(buf, sizeof buf, "%.3g GB", bytes / 1e9);
  } else if (bytes >= 1000 * 1000) {
    std::snprintf(buf, sizeof buf, "%.3g MB", bytes / 1e6);
  } else {
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(bytes));
  }
  return buf;
}

/// Writes every byte (a partial write or EINTR is continued); false on an error.
bool WriteAll(int fd, const std::string& content) {
  size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

/// Reads a FIFO or pipe opened non-blocking to its end, waiting at most the idle timeout
/// for each chunk (and for a writer to appear).
std::string ReadPipe(int fd, const std::string& path, const ReadOptions& o, uint64_t limit) {
  std::string out;
  char buf[1 << 16];
  // Once a writer has come (data read, or a hang-up seen), a read of 0 bytes is the end;
  // before, it only means that no writer has opened the FIFO yet.
  bool writerCame = false;
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n > 0) {
      writerCame = true;
      if (out.size() + static_cast<uint64_t>(n) > limit) {
        Fail(path, "more than the " + Size(limit) + " a " + o.what + " read from a FIFO or pipe may have");
      }
      out.append(buf, static_cast<size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) Fail(path, "read error (" + Errno() + ")");
    if (n == 0 && writerCame) return out;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, o.idleTimeoutMs);
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) Fail(path, "poll failed (" + Errno() + ")");
    if (ready == 0) {
      char secs[32];
      std::snprintf(secs, sizeof secs, "%g s", o.idleTimeoutMs / 1000.0);
      Fail(path, std::string(writerCame ? "a FIFO or pipe that stopped giving data for " : "a FIFO or pipe without a writer for ") +
                     secs);
    }
    if (p.revents & POLLHUP) writerCame = true;
  }
}

/// The final target of `path` through any chain of symlinks (the path itself if it is no
/// link or does not exist); relative link targets are taken from the link's directory.
std::string ResolveLinks(const std::string& path) {
  std::string p = path;
  for (int hop = 0; hop < 40; ++hop) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::string target(4096, '\0');
    const ssize_t n = ::readlink(p.c_str(), &target[0], target.size());
    if (n < 0) Fail(path, "cannot read the symlink " + p + " (" + Errno() + ")");
    target.resize(static_cast<size_t>(n));
    if (target.empty()) Fail(path, "the symlink " + p + " is empty");
    if (target[0] != '/') {
      const size_t slash = p.rfind('/');
      if (slash != std::string::npos) target = p.substr(0, slash + 1) + target;
    }
    p = target;
  }
  Fail(path, "too many levels of symbolic links");
}

/// Writes a FIFO, device or socket in place: opened without blocking (a FIFO without a
/// reader fails at once), then written blocking.
void WriteInPlace(const std::string& path, const std::string& target, const std::string& content) {
  Fd f(::open(target.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (f.fd < 0 && errno == ENXIO) Fail(path, "a FIFO without a reader (start the reader first)");
  if (f.fd < 0) Fail(path, "cannot open for writing (" + Errno() + ")");
  const int flags = ::fcntl(f.fd, F_GETFL);
  if (flags >= 0) ::fcntl(f.fd, F_SETFL, flags & ~O_NONBLOCK);
  if (!WriteAll(f.fd, content)) Fail(path, "write failed (" + Errno() + ")");
}

}  // namespace

std::string ReadWholeFile(const std::string& path, const ReadOptions& o) {
  if (path.empty()) throw std::runtime_error(std::string("an empty path is no ") + o.what);
  // Non-blocking, so that opening a FIFO without a writer returns at once.
  Fd f(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (f.fd < 0) Fail(path, "cannot open for reading (" + Errno() + ")");
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) Fail(path, "cannot stat (" + Errno() + ")");
  if (S_ISFIFO(st.st_mode)) {
    if (o.pipes == Pipes::kRefuse) Fail(path, std::string("not a regular file (a FIFO or pipe); a ") + o.what + " must be a regular file");
    return ReadPipe(f.fd, path, o, std::min(o.maxBytes, kMaxPipeBytes));
  }
  if (!S_ISREG(st.st_mode)) {
    Fail(path, std::string("not a regular file (") + KindOf(st.st_mode) + "); a " + o.what + " must be a regular file");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size > o.maxBytes) Fail(path, Size(size) + ", more than the " + Size(o.maxBytes) + " a " + o.what + " may have");
  // Read to the end, not just st_size bytes: /proc files report 0 and a file may grow;
  // never past the limit.
  std::string out;
  out.reserve(static_cast<size_t>(size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) Fail(path, "read error (" + Errno() + ")");
    if (n == 0) return out;
    if (out.size() + static_cast<uint64_t>(n) > o.maxBytes) {
      Fail(path, "more than the " + Size(o.maxBytes) + " a " + o.what + " may have");
    }
    out.append(buf, static_cast<size_t>(n));
  }
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  if (path.empty()) throw std::runtime_error("an empty path given for writing");
  if (path == "-") {
    if (!WriteAll(STDOUT_FILENO, content)) Fail("standard output", "write failed (" + Errno() + ")");
    return;
  }
  const std::string target = ResolveLinks(path);
  struct stat st {};
  const bool exists = ::stat(target.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) Fail(path, "is a directory");
  if (exists && !S_ISREG(st.st_mode)) {
    WriteInPlace(path, target, content);
    return;
  }
  // A regular or new file: a temporary file beside the target, renamed over it.
  const std::string tmp = target + ".tmp" + std::to_string(::getpid());
  ::unlink(tmp.c_str());  // ours from an earlier crash with the same PID, or another thread's: gone
  Fd f(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, exists ? 0600 : 0666));
  if (f.fd < 0) Fail(path, "cannot write (" + tmp + ": " + Errno() + ")");
  if (exists) {
    // The replaced file's owner where permitted (else it becomes ours, as any rewrite
    // would), then its mode (after the owner: chown clears set-id bits).
    [[maybe_unused]] const int owner = ::fchown(f.fd, st.st_uid, st.st_gid);
    ::fchmod(f.fd, st.st_mode & 07777);
  }
  const bool ok = WriteAll(f.fd, content) && ::fsync(f.fd) == 0;
  const int closed = ::close(f.fd);
  f.fd = -1;
  if (!ok || closed != 0) {
    const std::string why = Errno();
    ::unlink(tmp.c_str());
    Fail(path, "write failed (" + why + ")");
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = Errno();
    ::unlink(tmp.c_str());
    Fail(path, "cannot rename " + tmp + " into place (" + why + ")");
  }
  // The rename itself survives a crash once the directory is synced.
  const size_t slash = target.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : target.substr(0, slash);
  Fd d(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (d.fd >= 0) ::fsync(d.fd);
}

bool SameFile(const std::string& a, const std::string& b) {
  struct stat sa {}, sb {};
  if (a.empty() || b.empty() || ::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return S_ISREG(sa.st_mode) && S_ISREG(sb.st_mode) && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int RemoveStaleTempFiles(const std::string& dir) {
  DIR* d = ::opendir(dir.c_str());
  if (!d) return 0;
  int removed = 0;
  const long self = static_cast<long>(::getpid());
  while (const dirent* e = ::readdir(d)) {
    // NAME.tmpPID: a name, ".tmp" and only digits after it.
    const std::string name = e->d_name;
    const size_t at = name.rfind(".tmp");
    if (at == std::string::npos || at == 0 || at + 4 == name.size() || name.size() - at > 4 + 10) continue;
    if (name.find_first_not_of("0123456789", at + 4) != std::string::npos) continue;
    const long pid = std::strtol(name.c_str() + at + 4, nullptr, 10);
    if (pid <= 0 || pid == self) continue;
    // Only when no such process exists (EPERM: it exists, under another user).
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    const std::string file = dir + "/" + name;
    struct stat st {};
    if (::lstat(file.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::unlink(file.c_str()) == 0) ++removed;
  }
  ::closedir(d);
  return removed;
}

}  // namespace mrta::sim
