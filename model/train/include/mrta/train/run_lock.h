// One trainer per run directory: an exclusive flock on DIR/lock, held for as long as the
// run is open in this process; the kernel frees it however the process ends (a crash or
// kill -9 included), so a lock is never stale. The file holds the holder's PID, for the
// message a second trainer gets. The file itself stays (removing it would let two
// processes lock two different files of the same name).
#pragma once

#include <string>

namespace mrta::train {

class RunLock {
 public:
  /// Locks `dir` (an existing directory), creating DIR/lock if needed; throws
  /// std::runtime_error naming the directory and the holder's PID when another process
  /// (or another run object of this one) holds it.
  explicit RunLock(const std::string& dir);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

  /// The lock file's name inside a run directory.
  static constexpr const char* kFileName = "lock";

 private:
  int m_fd = -1;
};

}  // namespace mrta::train
