// Helpers shared by the test suites.
#pragma once

#include <fstream>
#include <string>

namespace mrta::test {

/// Path of a file under ../shared (the authors' data), or "" if ../shared is absent.
inline std::string SharedFile(const std::string& relative) {
  const std::string path = std::string(MRTA_SHARED_DIR) + "/" + relative;
  std::ifstream in(path);
  return in ? path : std::string();
}

}  // namespace mrta::test

/// Skips the test cleanly when a file of ../shared is missing.
#define MRTA_REQUIRE_SHARED(var, relative)                                   \
  const std::string var = ::mrta::test::SharedFile(relative);               \
  if (var.empty()) GTEST_SKIP() << "../shared/" << relative << " not present"
