// The fuzz suite's readers: thousands of mutated scenario, dataset, trace, weight-file,
// recipe, training-configuration, policy-spec, metrics, share-link and generator inputs, each in a
// child process (harness.h). Whatever is accepted must also work downstream (a scenario
// flies under a classical and a network policy and writes back what it read; a weight
// file flies a mission; a generated set is valid); whatever is refused must be refused
// with the one-line error that names the file (or the field).
//
// [SECTION] mutations, [SECTION] seeds, [SECTION] targets, [SECTION] main
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "../model/weights_support.h"
#include "harness.h"
#include "mrta/infer/network.h"
#include "mrta/infer/policy.h"
#include "mrta/infer/training_range.h"
#include "mrta/infer/weights.h"
#include "mrta/io/scenario_io.h"
#include "mrta/io/trace_io.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/policy.h"
#include "mrta/train/config.h"
#include "mrta/train/metrics.h"
#include "mrta/train/recipe.h"
#include "share/share_link.h"

namespace mrta::fuzz {
namespace {

namespace fs = std::filesystem;

// [SECTION] mutations

const char kAlphabet[] = "{}[]:,\"-+.eE0123456789 \n\tnulltruefalseNaNxyz\\=#@";
/// Numbers that have broken readers elsewhere: overflow, underflow, NaN spellings, 2^64.
const char* const kHostileNumbers[] = {"1e308", "-1e308", "1e309", "4.9e-324", "1e-320", "0", "-0", "nan", "NaN",
                                       "Infinity", "-1", "99999999999999999999", "18446744073709551616",
                                       "2147483648", "-2147483649", "1e20", "1e155", "0x10", "1e3", "", "0.5",
                                       "100001", "1e6", "1000001", "1e-9"};

const char* Hostile(sim::Rng& rng) { return kHostileNumbers[rng.Below(sizeof kHostileNumbers / sizeof *kHostileNumbers)]; }

/// Text mutations: deletions, insertions, replaced bytes (any byte: invalid UTF-8 too),
/// duplicated pieces, and numbers replaced by hostile ones.
std::string Mutate(std::string s, sim::Rng& rng) {
  const int edits = 1 + static_cast<int>(rng.Below(4));
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const size_t at = rng.Below(s.size());
    switch (rng.Below(7)) {
      case 0: s.erase(at, 1 + rng.Below(8)); break;
      case 1: s.insert(at, 1, kAlphabet[rng.Below(sizeof kAlphabet - 1)]); break;
      case 2: s[at] = kAlphabet[rng.Below(sizeof kAlphabet - 1)]; break;
      case 3: s[at] = static_cast<char>(rng.Below(256)); break;
      case 4: s.insert(at, s.substr(rng.Below(s.size()), rng.Below(16))); break;
      default: {
        const size_t start = s.find_first_of("0123456789", at);
        if (start == std::string::npos) break;
        const size_t end = s.find_first_not_of("0123456789.eE+-", start);
        s.replace(start, (end == std::string::npos ? s.size() : end) - start, Hostile(rng));
      }
    }
  }
  return s;
}

/// Binary mutations of a weight file: flipped bytes, a 32- or 64-bit field set to a
/// hostile value (lengths, counts, dimensions), truncation; then, half the time, the
/// checksum made right again, so that the structure checks are what must catch it.
std::string MutateWeights(std::string s, sim::Rng& rng) {
  static const uint64_t kValues[] = {0, 1, 0xFFFFFFFFull, 0x7FFFFFFFull, 0x80000000ull, 1ull << 31, 1ull << 40,
                                     1ull << 62, ~0ull, 65536, 4097};
  switch (rng.Below(3)) {
    case 0:
      for (int i = 0, n = 1 + static_cast<int>(rng.Below(4)); i < n; ++i) s[rng.Below(s.size())] ^= static_cast<char>(1 + rng.Below(255));
      break;
    case 1: {
      const uint64_t v = kValues[rng.Below(sizeof kValues / sizeof *kValues)];
      const size_t width = rng.Below(2) ? 8 : 4, at = rng.Below(s.size() > width ? s.size() - width : 1);
      for (size_t b = 0; b < width && at + b < s.size(); ++b) s[at + b] = static_cast<char>((v >> (8 * b)) & 0xFF);
      break;
    }
    default: s.resize(rng.Below(s.size())); break;
  }
  if (s.size() > 4 && rng.Below(2)) {
    const uint32_t crc = infer::Crc32(s.data(), s.size() - 4);
    for (int b = 0; b < 4; ++b) s[s.size() - 4 + b] = static_cast<char>((crc >> (8 * b)) & 0xFF);
  }
  return s;
}

// [SECTION] seeds

std::vector<sim::Scenario> Generated(const char* generator, int tasks, int robots, int count) {
  sim::GeneratorSpec spec;
  spec.generator = generator;
  spec.tasks = tasks;
  spec.count = count;
  spec.fleet.robots = robots;
  return sim::Generate(spec);
}

/// Valid scenarios: the generators', and odd ones at the format's edges (deadlines of
/// 1e20 h, 1000 km/h, a 1 m and a 1e6 km area, a range too short for any task).
std::vector<std::string> ScenarioSeeds() {
  std::vector<std::string> out;
  for (const char* g : {"paper", "flood", "authors"}) out.push_back(io::ScenarioToJson(Generated(g, 7, 2, 1)[0]));
  sim::Scenario odd = Generated("paper", 6, 3, 1)[0];
  odd.tasks[2].deadlineH = 1e20;
  out.push_back(io::ScenarioToJson(odd));
  odd.fleet.speedKmh = 1000;
  out.push_back(io::ScenarioToJson(odd));
  sim::Scenario tiny = odd;
  for (double* v : {&tiny.widthKm, &tiny.heightKm, &tiny.depotX, &tiny.depotY}) *v *= 1e-3;
  for (sim::Task& t : tiny.tasks) t.x *= 1e-3, t.y *= 1e-3;
  out.push_back(io::ScenarioToJson(tiny));
  sim::Scenario huge = odd;
  for (double* v : {&huge.widthKm, &huge.heightKm, &huge.depotX, &huge.depotY}) *v *= 1e6;
  for (sim::Task& t : huge.tasks) t.x *= 1e6, t.y *= 1e6;
  out.push_back(io::ScenarioToJson(huge));
  odd.fleet.rangeKm = 1e-9;
  out.push_back(io::ScenarioToJson(odd));
  return out;
}

std::string TraceSeed() {
  const sim::Scenario s = Generated("paper", 6, 2, 1)[0];
  sim::Mission m(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  sim::Rng rng(1);
  const sim::Outcome o = sim::FlyMission(m, *sim::MakeClassicalPolicy("edf"), rng);
  io::TraceRecord t;
  t.name = s.name;
  t.policy = "edf";
  t.rules = "paper";
  t.robots = 2;
  for (const sim::Decision& d : m.Decisions()) t.decisions.emplace_back(d.robot, d.node);
  t.completed = o.completed;
  t.distanceKm = o.distanceKm;
  t.cost = o.cost;
  return io::TraceToJson(t) + "\n";
}

std::string ReadSource(const std::string& relative) {
  return sim::ReadWholeFile(std::string(MRTA_SOURCE_DIR) + "/" + relative);
}

// [SECTION] targets

/// An input kind: valid seeds, the file name they are written to, how to mutate them
/// and what reading one must do.
struct Target {
  std::string name;
  std::vector<std::string> seeds;
  std::string file;
  std::function<std::string(std::string, sim::Rng&)> mutate;
  std::function<Outcome(const std::string& path)> read;
  int cases;
};

/// Flies `s` under EDF and a small pooled CAM, checks the outcome, the training-range
/// warnings and the write-back; kUnclear if any of it fails.
Outcome FlyEverything(const sim::Scenario& s) {
  const auto problem = std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper);
  static const auto cam = std::make_shared<const infer::Network>(
      infer::RandomWeights(infer::ModelKind::kCam, infer::ContextKind::kPooled, 16, 2, 3));
  for (int which = 0; which < 2; ++which) {
    std::unique_ptr<sim::Policy> policy =
        which == 0 ? sim::MakeClassicalPolicy("edf") : infer::MakeNetworkPolicy(cam, {}, "cam");
    if (which == 1 && s.NumTasks() > 300) break;  // the network's missions are O(N^2) per decision sweep
    sim::Mission m(problem);
    sim::Rng rng(1);
    const sim::Outcome o = sim::FlyMission(m, *policy, rng);
    if (o.completed < 0 || o.completed > s.NumTasks() || std::isnan(o.cost)) return Outcome::kUnclear;
  }
  infer::TrainingRangeWarnings(cam->weights(), {s});
  std::vector<std::string> warnings;
  const sim::Scenario back = io::ParseScenario(io::ScenarioToJson(s), "write-back", &warnings);
  return back.NumTasks() == s.NumTasks() && back.fleet.robots == s.fleet.robots ? Outcome::kAccepted : Outcome::kUnclear;
}

Outcome ReadScenarios(const std::string& path) {
  try {
    for (const sim::Scenario& s : io::LoadScenarios(path).scenarios) {
      if (FlyEverything(s) != Outcome::kAccepted) return Outcome::kUnclear;
    }
    return Outcome::kAccepted;
  } catch (const io::InputError& e) {
    return OneLineNaming(e.what(), path) ? Outcome::kClearError : Outcome::kUnclear;
  }
}

Outcome ReadTrace(const std::string& path) {
  try {
    const auto problem = std::make_shared<const sim::Problem>(Generated("paper", 6, 2, 1)[0], sim::RuleSet::kPaper);
    for (const io::TraceRecord& t : io::LoadTrace(path)) {
      // As mrta replay: every decision checked before it is stepped.
      sim::Mission m(problem);
      for (const auto& [robot, node] : t.decisions) {
        if (m.Done() || robot != m.Robot() || !m.WhyInfeasible(node).empty()) break;
        m.Step(node);
      }
    }
    return Outcome::kAccepted;
  } catch (const io::InputError& e) {
    return OneLineNaming(e.what(), path) ? Outcome::kClearError : Outcome::kUnclear;
  }
}

Outcome ReadWeights(const std::string& path) {
  try {
    const auto network = std::make_shared<const infer::Network>(infer::WeightFile::Read(path));
    const int robots = network->config().context == infer::ContextKind::kPaper ? network->config().robots : 2;
    if (robots > 50) return Outcome::kAccepted;
    const auto problem = std::make_shared<const sim::Problem>(Generated("paper", 8, robots, 1)[0], sim::RuleSet::kPaper);
    sim::Mission m(problem);
    sim::Rng rng(1);
    sim::FlyMission(m, *infer::MakeNetworkPolicy(network, {}, "w"), rng);
    return Outcome::kAccepted;
  } catch (const infer::WeightError& e) {
    return OneLineNaming(e.what(), path) ? Outcome::kClearError : Outcome::kUnclear;
  }
}

Outcome ReadRecipe(const std::string& path) {
  try {
    const train::Recipe r = train::Recipe::Parse(sim::ReadWholeFile(path), path);
    for (size_t i = 0; i < r.stages.size(); ++i) r.StageConfig(i, "DIR");
    return Outcome::kAccepted;
  } catch (const std::invalid_argument& e) {
    return OneLineNaming(e.what(), path) ? Outcome::kClearError : Outcome::kUnclear;
  }
}

Outcome ReadConfig(const std::string& path) {
  train::TrainConfig c;
  const std::string problem = c.Apply(sim::ReadWholeFile(path));
  if (!problem.empty()) return problem.find('\n') == std::string::npos ? Outcome::kClearError : Outcome::kUnclear;
  return c.Check().empty() ? Outcome::kAccepted : Outcome::kUnclear;
}

Outcome ReadMetrics(const std::string& path) {
  // Metrics lines are read leniently: a bad line is skipped, never an error.
  train::ReadMetricsFile(path);
  return Outcome::kAccepted;
}

Outcome ReadPolicySpec(const std::string& path) {
  const std::string spec = sim::ReadWholeFile(path);
  try {
    const std::optional<infer::NetworkSpec> parsed = infer::ParseNetworkSpec(spec);
    if (!parsed) return Outcome::kClearError;  // not a network spec: the caller's "unknown policy"
    const std::optional<infer::NetworkSpec> again = infer::ParseNetworkSpec(parsed->ToText());
    return again && again->ToText() == parsed->ToText() ? Outcome::kAccepted : Outcome::kUnclear;
  } catch (const std::invalid_argument& e) {
    return OneLineNaming(e.what(), "policy '") ? Outcome::kClearError : Outcome::kUnclear;
  }
}

/// A generator spec from hostile numbers: refused by CheckGeneratorSpec with
/// "FIELD: ...", or generated, and then every scenario valid (and quick: a hang here is
/// the `--width nan` bug).
Outcome GenerateHostile(uint64_t seed) {
  sim::Rng rng(seed);
  sim::GeneratorSpec spec;
  const char* const generators[] = {"paper", "authors", "flood", "", "nope"};
  spec.generator = generators[rng.Below(5)];
  auto number = [&](double fallback) { return rng.Below(3) ? fallback : std::strtod(Hostile(rng), nullptr); };
  auto whole = [&](int fallback) {
    const double v = number(fallback);
    return std::isfinite(v) && std::fabs(v) < 2e9 ? static_cast<int>(v) : fallback + 1000000;
  };
  spec.tasks = std::min(whole(6), rng.Below(4) ? 40 : 1000000);
  spec.count = std::min(whole(2), 3);
  spec.seed = rng.Below(4) ? rng.Bits() : ~0ull;
  spec.fleet.robots = whole(2);
  spec.fleet.capacity = whole(10);
  spec.fleet.rangeKm = number(4);
  spec.fleet.speedKmh = number(10);
  spec.widthKm = number(1);
  spec.heightKm = number(1);
  if (rng.Below(4) == 0) spec.widthKm = std::nan("");
  const std::string problem = sim::CheckGeneratorSpec(spec);
  if (!problem.empty()) return problem.find(": ") != std::string::npos ? Outcome::kClearError : Outcome::kUnclear;
  for (const sim::Scenario& s : sim::Generate(spec)) {
    if (sim::HasErrors(sim::Validate(s))) return Outcome::kUnclear;
  }
  return Outcome::kAccepted;
}

/// Links as `mrta share` and the studio write them: a generator reference, quantized
/// scenarios (an edited one, a dynamic one) with a network, a view and a playback time.
std::vector<std::string> ShareLinkSeeds() {
  std::vector<std::string> links;
  share::SharedMission m;
  m.scenario = Generated("flood", 12, 3, 2)[1];
  links.push_back("index.html" + share::EncodeShareLink(m));
  m.scenario.name = "edited";
  m.scenario.tasks[0].x *= 0.5;
  m.policy = share::SharedPolicyFromSpec("cam:assets/policies/cam-pooled.bin,best=16,t=0.5");
  m.timeH = 0.25;
  m.view = share::SharedView{0.4, 0.6, 2.0};
  links.push_back("https://example.org/mrta/index.html" + share::EncodeShareLink(m));
  m.scenario = Generated("paper", 8, 2, 1)[0];
  m.scenario.name = "mine";
  m.rules = sim::RuleSet::kAuthorsCode;
  m.policy = share::SharedPolicyFromSpec("slack");
  links.push_back(share::EncodeShareLink(m));
  return links;
}

/// A share link (its text, as `mrta share --decode` and the studio's --open take it):
/// decoded to a valid scenario that flies and encodes again, or refused with one line.
Outcome ReadShareLink(const std::string& path) {
  const std::string link = sim::ReadWholeFile(path);
  try {
    const share::SharedMission m = share::DecodeShareLink(link);
    if (sim::HasErrors(sim::Validate(m.scenario))) return Outcome::kUnclear;
    if (FlyEverything(m.scenario) != Outcome::kAccepted) return Outcome::kUnclear;
    const share::SharedMission again = share::DecodeShareLink(share::EncodeShareLink(m));
    return again.scenario.NumTasks() == m.scenario.NumTasks() ? Outcome::kAccepted : Outcome::kUnclear;
  } catch (const std::invalid_argument& e) {
    return OneLineNaming(e.what(), "share link: ") ? Outcome::kClearError : Outcome::kUnclear;
  }
}

// [SECTION] main

std::vector<Target> Targets() {
  std::vector<Target> t;
  const auto text = [](std::string s, sim::Rng& rng) { return Mutate(std::move(s), rng); };
  t.push_back({"scenario", ScenarioSeeds(), "s.json", text, ReadScenarios, 3000});
  std::string dataset;
  for (const sim::Scenario& s : Generated("flood", 5, 2, 3)) dataset += io::ScenarioToJson(s) + "\n\n";
  t.push_back({"dataset", {dataset}, "d.jsonl", text, ReadScenarios, 1500});
  t.push_back({"trace", {TraceSeed()}, "t.jsonl", text, ReadTrace, 1500});
  std::vector<std::string> weights;
  for (auto kind : {infer::ModelKind::kCam, infer::ModelKind::kAm}) {
    for (auto context : {infer::ContextKind::kPaper, infer::ContextKind::kPooled}) {
      infer::WeightFile w = infer::RandomWeights(kind, context, 16, 2, 7);
      if (context == infer::ContextKind::kPooled) w.trained = {100, 500, 5, 20};
      weights.push_back(w.Serialize());
    }
  }
  t.push_back({"weights", weights, "w.bin", MutateWeights, ReadWeights, 2500});
  std::vector<std::string> recipes;
  for (const char* r : {"cam", "am", "am-pooled", "cam-pooled"}) {
    recipes.push_back(ReadSource(std::string("assets/policies/recipes/") + r + ".recipe"));
  }
  t.push_back({"recipe", recipes, "r.recipe", text, ReadRecipe, 1500});
  t.push_back({"config", {train::TrainConfig().ToText()}, "config.txt", text, ReadConfig, 1000});
  t.push_back({"metrics", {"{\"type\":\"step\",\"epoch\":0,\"step\":1,\"cost\":0.5}\n{\"type\":\"epoch\",\"epoch\":0}\n"},
               "metrics.jsonl", text, ReadMetrics, 500});
  t.push_back({"policy-spec", {"cam:x.bin,best=16,t=1.5", "am:y.bin,sample,threads=2,actions=timely", "cam:z.bin"},
               "spec.txt", text, ReadPolicySpec, 1000});
  t.push_back({"share-link", ShareLinkSeeds(), "link.txt", text, ReadShareLink, 1500});
  return t;
}

}  // namespace
}  // namespace mrta::fuzz

int main(int argc, char** argv) {
  using namespace mrta;
  using namespace mrta::fuzz;
  const double scale = argc > 1 ? std::atof(argv[1]) : 1.0;  // fewer or more cases (1 = the standing suite)
  const std::string dir = (fs::temp_directory_path() / ("mrta-fuzz-inputs-" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  Suite suite("inputs", dir, 250);
  sim::Rng rng(20261215);
  for (const Target& target : Targets()) {
    const std::string path = dir + "/" + target.file;
    const int n = std::max(1, static_cast<int>(target.cases * scale));
    for (int i = 0; i < n; ++i) {
      const std::string& seed = target.seeds[static_cast<size_t>(i) % target.seeds.size()];
      // The seeds themselves, every truncation of the first (up to a point), then mutations.
      std::string input = i < static_cast<int>(target.seeds.size()) ? seed
                          : i < 200 && i < static_cast<int>(target.seeds[0].size()) ? target.seeds[0].substr(0, i)
                                                                                     : target.mutate(seed, rng);
      suite.Run(target.name + " #" + std::to_string(i), input, [path, input, read = target.read] {
        std::ofstream(path, std::ios::binary | std::ios::trunc) << input;
        return read(path);
      });
    }
  }
  for (int i = 0; i < static_cast<int>(2000 * scale); ++i) {
    suite.Run("generator #" + std::to_string(i), "generator case " + std::to_string(i), [i] { return GenerateHostile(i); });
  }
  const bool ok = suite.Report();
  if (ok) fs::remove_all(dir);
  return ok ? 0 : 1;
}
