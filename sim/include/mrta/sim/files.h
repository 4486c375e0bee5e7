// Whole-file reading and writing, shared by every reader and writer of the project: the
// one place that decides what a path may be (a regular file, a symlink, a FIFO, a device,
// "-"), how much may be read from it, and how a file is replaced.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace mrta::sim {

/// The readers' size limits (the formats' own bounds, checked before anything is allocated).
constexpr uint64_t kMiB = uint64_t{1} << 20;
/// key=value text: training configurations, recipes, settings.
constexpr uint64_t kMaxTextFileBytes = 16 * kMiB;
/// Scenarios, datasets, traces, metrics logs: `mrta gen` writes at most 5e7 tasks per
/// file, about 3 GB of text.
constexpr uint64_t kMaxDataFileBytes = 4096 * kMiB;
/// Weight files (the largest architecture ModelConfig::Check admits that anyone trains is
/// far smaller) and checkpoints (weights, Adam's two moments and the baseline's weights).
constexpr uint64_t kMaxWeightFileBytes = 1024 * kMiB;
constexpr uint64_t kMaxCheckpointBytes = 4096 * kMiB;
/// What is read from a FIFO or pipe at most, whatever the format allows.
constexpr uint64_t kMaxPipeBytes = 256 * kMiB;

/// Whether a reader takes FIFOs and pipes.
enum class Pipes {
  kRead,    ///< read to their end (at most kMaxPipeBytes): `<(mrta gen ...)`, /dev/stdin from a pipe
  kRefuse,  ///< only regular files (binary formats, files whose size must be known)
};

/// How ReadWholeFile treats a path, e.g. {kMaxWeightFileBytes, Pipes::kRefuse, "weight file"}.
struct ReadOptions {
  /// Larger files are refused before anything is read.
  uint64_t maxBytes = kMaxDataFileBytes;
  Pipes pipes = Pipes::kRead;
  /// What the file is, for messages ("weight file", "dataset").
  const char* what = "file";
  /// A FIFO without a writer, or a pipe that stays silent, this long is an error.
  int idleTimeoutMs = 10000;
};

/// Reads a whole file. Regular files (and with Pipes::kRead, FIFOs and pipes) only:
/// directories, character and block devices (/dev/zero, a terminal) and sockets are
/// refused, as is anything larger than the limit, and a FIFO never blocks for longer than
/// the idle timeout. Throws std::runtime_error with one line naming the path, e.g.
/// "cam.bin: not a regular file (a FIFO); a weight file must be a regular file".
std::string ReadWholeFile(const std::string& path, const ReadOptions& options = {});

/// The one writer of the project. Writes `content` to `path`:
/// - a regular file or a new one is replaced atomically: a temporary file NAME.tmpPID in
///   the same directory, written, flushed and synced, renamed over NAME, the directory
///   synced; a crash leaves the old file or the new one (and perhaps the temporary file,
///   RemoveStaleTempFiles). An existing file keeps its mode (and, where permitted, its
///   owner and group); a new one gets 0666 less the umask.
/// - a symlink (a chain of them) writes its final target as above, in the target's
///   directory: the link stays a link. A dangling link creates its target.
/// - a FIFO, character device or socket (/dev/null, /dev/stdout, a terminal) is written
///   directly, without a temporary file or rename; a FIFO without a reader is an error
///   (never a wait).
/// - "-" is standard output.
/// An empty path and a directory are refused. Throws std::runtime_error naming the path.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// True if both paths exist and are the same regular file (device and inode, through
/// symlinks and hard links). Devices and FIFOs are never "the same file" as an input.
bool SameFile(const std::string& a, const std::string& b);

/// Removes the temporary files WriteFileAtomic leaves when a process dies mid-write
/// (NAME.tmpPID directly inside `dir`) whose process no longer exists; never one of this
/// process or of a live one. Returns how many were removed; a missing `dir` is 0.
int RemoveStaleTempFiles(const std::string& dir);

}  // namespace mrta::sim
