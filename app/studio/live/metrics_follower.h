// Follows a training run's metrics.jsonl that another process appends to (`mrta train` in
// a terminal, a data-parallel run's rank 0, a run on a shared file system): each Poll
// reads what was added since the last one, complete lines only, and starts again from the
// top when the file was replaced or cut (a resumed run rewrites it, atomically, without
// the lines after its checkpoint). Reads never block (a FIFO is refused) and are bounded
// by sim::kMaxDataFileBytes. One owner, not thread-safe (the UI thread polls it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mrta::studio {

class MetricsFollower {
 public:
  /// What one Poll found.
  struct Update {
    bool restarted = false;          ///< the file is new, replaced or cut: drop the lines had so far
    std::vector<std::string> lines;  ///< the complete lines added (without '\n'), in order
    std::string error;               ///< "" or why the file cannot be read now (e.g. not there yet)
  };

  explicit MetricsFollower(std::string path);

  /// Reads what was added since the last call.
  Update Poll();
  const std::string& path() const { return m_path; }
  /// Seconds since the epoch of the file's last change seen by Poll (0 before any).
  double modifiedAt() const { return m_modifiedAt; }

 private:
  std::string m_path;
  bool m_open = false;       // a version of the file has been read from
  uint64_t m_device = 0, m_inode = 0;
  uint64_t m_offset = 0;     // bytes of that version consumed
  std::string m_partial;     // an incomplete last line, kept for the next Poll
  double m_modifiedAt = 0;
};

}  // namespace mrta::studio
