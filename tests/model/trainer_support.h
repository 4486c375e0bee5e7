// Helpers of the trainer's test suites (test_trainer, test_imitation, test_selection):
// tiny runs in temporary directories.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "../test_support.h"
#include "mrta/train/trainer.h"

namespace mrta::train {

namespace fs = std::filesystem;
using test::Lines;

/// A tiny run: 15-25 tasks, 4 robots (paper) or 2-6 (pooled), 3 batches of 8 per epoch.
inline 
TrainConfig Tiny(infer::ModelKind kind, infer::ContextKind context) {
  TrainConfig c;
  c.model.kind = kind;
  c.model.context = context;
  c.model.embed = 32;
  c.model.heads = 4;
  c.model.layers = 1;
  c.model.feedForward = 64;
  c.model.robots = context == infer::ContextKind::kPaper ? 4 : 0;
  c.tasksMin = 15;
  c.tasksMax = context == infer::ContextKind::kPaper ? 15 : 25;
  c.robotsMin = context == infer::ContextKind::kPaper ? 4 : 2;
  c.robotsMax = context == infer::ContextKind::kPaper ? 4 : 6;
  c.epochs = 2;
  c.batch = 8;
  c.instancesPerEpoch = 24;
  c.baselineInstances = 16;
  c.validationInstances = 8;
  c.threads = 1;
  c.learningRate = 1e-3;
  return c;
}

inline std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/mrta_train_" + name;
  fs::remove_all(d);
  return d;
}

/// A number field of a metrics line (NaN when absent or null).
inline double Field(const std::string& line, const std::string& key) {
  const size_t at = line.find("\"" + key + "\":");
  return at == std::string::npos ? std::nan("") : std::strtod(line.c_str() + at + key.size() + 3, nullptr);
}

/// Runs `t` until it has written an epoch line (or the run ends), then stops it.
inline void RunToEpochEnd(Trainer& t) {
  std::atomic<bool> stop{false};
  t.Run(&stop, [&](const Metric& m) { stop = m.json.find("\"type\":\"epoch\"") != std::string::npos; });
}


/// Trains `c` to the end in a fresh Dir(name); returns the path of its policy-last.bin.
inline std::string TrainedPolicy(const TrainConfig& c, const std::string& name) {
  const std::string dir = Dir(name);
  Trainer(c, dir).Run(nullptr);
  return dir + "/policy-last.bin";
}


/// Waits until `done()` or `seconds` pass; false on the timeout.
inline bool WaitFor(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}


}  // namespace mrta::train
