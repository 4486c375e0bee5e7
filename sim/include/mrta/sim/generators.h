// Seeded scenario generators. Arithmetic only (no C library transcendental functions),
// so the same seed gives bit-identical scenarios natively and in WebAssembly.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mrta/sim/scenario.h"

namespace mrta::sim {

/// What to generate. The fleet and area are copied into every scenario.
struct GeneratorSpec {
  std::string generator = "paper";  ///< "paper", "authors" or "flood"
  int tasks = 200;
  int count = 100;
  uint64_t seed = 1234;
  Fleet fleet;
  double widthKm = 1.0;
  double heightKm = 1.0;
};

/// "paper", "authors", "flood".
std::vector<std::string> GeneratorNames();

/// The paper's distribution (defaults table of docs/rules.md#mission): depot and tasks uniform
/// in the area, deadlines uniform in [0.1, 1) h. Scenario s uses its own stream
/// (seed, s), so scenario s is the same whatever `count` is.
std::vector<Scenario> GeneratePaper(const GeneratorSpec& spec);

/// The authors' test sets, bit for bit: numpy's legacy seed, then all depots (S x 2),
/// all task locations (S x N x 2), all deadlines 0.1 + 0.9 U (S x N). With seed 1234,
/// 100 scenarios and N in {50, 100, 200, 500} these are data/authors/tasksN.jsonl.
/// Locations are scaled to the area (identity for the 1 x 1 km default).
std::vector<Scenario> GenerateAuthors(const GeneratorSpec& spec);

/// Flood response (docs/scenarios.md#flood): a river meanders across the area; victims
/// live in neighbourhoods (clusters) near it and, more sparsely, across the flood plain;
/// a victim's deadline is when the rising water reaches them plus how long they can
/// hold out, clamped to [0.1, 1) h; the depot stands on dry ground, placed to keep tours short.
std::vector<Scenario> GenerateFlood(const GeneratorSpec& spec);

/// The geography behind flood scenario `index` of `spec` (for maps): the river polyline
/// (km, left to right) and how far the flood plain reaches from it.
struct FloodGeography {
  std::vector<double> riverX, riverY;
  double plainKm = 0.0;
};
FloodGeography FloodRiver(const GeneratorSpec& spec, int index);

/// Reads back the label a generator gives its scenarios ("flood-200-s7-003",
/// "authors-200-000"): generator, task count, seed and index; false for any other name.
bool ParseGeneratedName(const std::string& name, std::string* generator, int* tasks, uint64_t* seed,
                        int* index);

/// Largest tasks x count of one Generate() call (about 1.2 GB of scenarios in memory).
constexpr double kMaxGeneratedTasks = 5e7;

/// "" if `spec` can be generated, else the first problem as "FIELD: PROBLEM", the field
/// named as `mrta gen`'s option ("width: must be a finite number > 0 km, got nan"): a
/// known generator, tasks in 1..kMaxTasks, count >= 1 with tasks x count at most
/// kMaxGeneratedTasks, the authors' seed below 2^32, and the fleet and area as a
/// scenario's (sim::Validate: finite, > 0, robots 1..kMaxRobots, sides up to kMaxAreaKm).
std::string CheckGeneratorSpec(const GeneratorSpec& spec);

/// Dispatches on spec.generator; throws std::invalid_argument with CheckGeneratorSpec's
/// problem before anything is generated.
std::vector<Scenario> Generate(const GeneratorSpec& spec);

}  // namespace mrta::sim
