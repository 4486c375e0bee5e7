// Helpers shared by the test suites.
#pragma once

#include <fstream>
#include <string>
#include <vector>

namespace mrta::test {

/// Path of a file under ../shared (the authors' data), or "" if ../shared is absent.
inline std::string SharedFile(const std::string& relative) {
  const std::string path = std::string(MRTA_SHARED_DIR) + "/" + relative;
  std::ifstream in(path);
  return in ? path : std::string();
}

/// The lines of a text file (none if it cannot be read).
inline std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace mrta::test

/// Skips the test cleanly when a file of ../shared is missing.
#define MRTA_REQUIRE_SHARED(var, relative)                                   \
  const std::string var = ::mrta::test::SharedFile(relative);               \
  if (var.empty()) GTEST_SKIP() << "../shared/" << relative << " not present"
