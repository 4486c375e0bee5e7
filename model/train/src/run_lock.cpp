#include "mrta/train/run_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace mrta::train {

RunLock::RunLock(const std::string& dir) {
  const std::string file = dir + "/" + kFileName;
  m_fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (m_fd < 0) {
    throw std::runtime_error(dir + ": cannot lock the run directory (" + file + ": " + std::strerror(errno) + ")");
  }
  int rc;
  do {
    rc = ::flock(m_fd, LOCK_EX | LOCK_NB);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    const int why = errno;
    // The holder wrote its PID when it took the lock.
    char buf[32] = {0};
    const ssize_t n = ::pread(m_fd, buf, sizeof buf - 1, 0);
    ::close(m_fd);
    m_fd = -1;
    if (why != EWOULDBLOCK) {
      throw std::runtime_error(dir + ": cannot lock the run directory (" + file + ": " + std::strerror(why) + ")");
    }
    std::string pid = n > 0 ? std::string(buf, static_cast<size_t>(n)) : "";
    pid = pid.substr(0, pid.find_first_not_of("0123456789"));
    throw std::runtime_error(dir + " is in use by another trainer (" +
                             (pid.empty() ? std::string("PID unknown") : "PID " + pid) + ", which holds " + file +
                             "); wait for it to end or stop it first");
  }
  // The PID for a second trainer's message (without it the lock holds all the same).
  const std::string pid = std::to_string(::getpid()) + "\n";
  const bool noted = ::ftruncate(m_fd, 0) == 0 && ::pwrite(m_fd, pid.data(), pid.size(), 0) == static_cast<ssize_t>(pid.size());
  (void)noted;
}

RunLock::~RunLock() {
  if (m_fd >= 0) ::close(m_fd);  // releases the flock
}

}  // namespace mrta::train
