// Whole-file reading and atomic writing, shared by every reader and writer of the project.
#pragma once

#include <stdexcept>
#include <string>

namespace mrta::sim {

/// Reads a whole file; throws std::runtime_error("PATH: cannot open for reading").
std::string ReadWholeFile(const std::string& path);

/// Writes `content` to `path` atomically: a temporary file beside it, flushed and
/// synced, then renamed over `path`, so a crash leaves the old file or the new one,
/// never a mix. Throws std::runtime_error naming the path on failure.
void WriteFileAtomic(const std::string& path, const std::string& content);

}  // namespace mrta::sim
