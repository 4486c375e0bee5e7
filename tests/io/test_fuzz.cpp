// Fuzz-style robustness: thousands of truncated and mutated scenario and trace files.
// Each must give a valid scenario (or trace) or a one-line InputError; never a crash,
// a hang or another exception type.
#include <gtest/gtest.h>

#include <fstream>

#include "mrta/io/scenario_io.h"
#include "mrta/io/trace_io.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"

namespace mrta::io {
namespace {

const char kAlphabet[] = "{}[]:,\"-+.eE0123456789 \nnulltruefalseNaNxyz\\";

std::string Mutate(std::string s, sim::Rng& rng) {
  const int edits = 1 + static_cast<int>(rng.Below(4));
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const size_t at = rng.Below(s.size());
    switch (rng.Below(5)) {
      case 0: s.erase(at, 1 + rng.Below(8)); break;                        // delete a run
      case 1: s.insert(at, 1, kAlphabet[rng.Below(sizeof kAlphabet - 1)]); break;
      case 2: s[at] = kAlphabet[rng.Below(sizeof kAlphabet - 1)]; break;   // replace
      case 3: s[at] = static_cast<char>(rng.Below(256)); break;            // any byte
      default: s.insert(at, s.substr(rng.Below(s.size()), rng.Below(16))); // duplicate a piece
    }
  }
  return s;
}

TEST(Fuzz, TruncatedAndMutatedScenariosGiveAScenarioOrACleanError) {
  sim::GeneratorSpec spec;
  spec.generator = "paper";
  spec.tasks = 6;
  spec.count = 1;
  spec.fleet.robots = 2;
  const std::string good = ScenarioToJson(sim::Generate(spec)[0]);
  const std::string path = ::testing::TempDir() + "/mrta_fuzz.jsonl";
  sim::Rng rng(2024);
  int parsed = 0, rejected = 0;
  auto check = [&](const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
    try {
      const ScenarioFile f = LoadScenarios(path);
      ++parsed;
      // Whatever parses must also fly.
      for (const sim::Scenario& s : f.scenarios) {
        sim::Mission m(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
        sim::Rng r(1);
        sim::FlyMission(m, *sim::MakeClassicalPolicy("random"), r);
      }
    } catch (const InputError& e) {
      ++rejected;
      const std::string msg = e.what();
      ASSERT_EQ(msg.rfind(path, 0), 0u) << msg;  // names the file
      ASSERT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  };
  for (size_t cut = 0; cut <= good.size(); ++cut) check(good.substr(0, cut));
  for (int i = 0; i < 4000; ++i) check(Mutate(good, rng) + (i % 3 == 0 ? "\n" + Mutate(good, rng) : ""));
  EXPECT_GT(parsed, 10);
  EXPECT_GT(rejected, 1000);
}

TEST(Fuzz, MutatedTracesGiveATraceOrACleanError) {
  TraceRecord t;
  t.name = "x";
  t.policy = "edf";
  t.rules = "paper";
  t.decisions = {{0, 1}, {1, 2}, {0, 0}};
  t.completed = 2;
  t.distanceKm = 1.5;
  t.cost = -0.5;
  const std::string good = TraceToJson(t);
  const std::string path = ::testing::TempDir() + "/mrta_fuzz_trace.jsonl";
  sim::Rng rng(7);
  for (int i = 0; i < 3000; ++i) {
    std::ofstream(path, std::ios::binary) << (i < static_cast<int>(good.size()) ? good.substr(0, i) : Mutate(good, rng));
    try {
      LoadTrace(path);
    } catch (const InputError& e) {
      ASSERT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace mrta::io
