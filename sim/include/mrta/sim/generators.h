// Seeded scenario generators. Arithmetic only (no C library transcendental functions),
// so the same seed gives bit-identical scenarios natively and in WebAssembly.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mrta/sim/rng.h"
#include "mrta/sim/scenario.h"

namespace mrta::sim {

/// Dynamic missions (docs/scenarios.md#dynamic-missions): a share of the victims known at
/// t = 0, the others reported during the mission; UAVs lost at random times.
struct DynamicSpec {
  double knownShare = 1.0;        ///< in [0, 1]; 1: every victim known at the start
  /// Expected UAVs lost per mission, >= 0: each UAV is lost with probability
  /// min(1, this / robots), at a time uniform in [0, 1) h.
  double lossesPerMission = 0.0;
  bool Static() const { return knownShare >= 1.0 && lossesPerMission <= 0.0; }
};

/// A victim is reported at the latest this long before its deadline (hours).
constexpr double kReportLeadH = 0.05;

/// What to generate. The fleet and area are copied into every scenario.
struct GeneratorSpec {
  std::string generator = "paper";  ///< "paper", "authors" or "flood"
  int tasks = 200;
  int count = 100;
  uint64_t seed = 1234;
  Fleet fleet;
  double widthKm = 1.0;
  double heightKm = 1.0;
  /// Dynamic variants (paper and flood): applied after the static scenario is drawn, from
  /// a stream of its own, so the static part is the static scenario's, bit for bit.
  DynamicSpec dynamic;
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
/// "authors-200-000", and for dynamic variants "flood-200-s7-003-k50-l1": 50 % known at
/// the start, one loss per mission on average): generator, task count, seed and index
/// (and the dynamic spec, when `dynamic` is given); false for any other name.
bool ParseGeneratedName(const std::string& name, std::string* generator, int* tasks, uint64_t* seed,
                        int* index, DynamicSpec* dynamic = nullptr);

/// Makes `scenario` dynamic: each task is unknown at the start with probability
/// 1 - knownShare, and then reported at reportH[k - 1] (hours; the flood front's arrival for
/// flood scenarios), clamped to [0, deadline - kReportLeadH]; losses as DynamicSpec says.
/// Draws from `rng` only. Used by the generators and the trainer's dynamic mixtures.
void AddDynamics(Scenario* scenario, const DynamicSpec& dynamic, Rng& rng, const std::vector<double>& reportH);

/// Dispatches on spec.generator; throws std::invalid_argument for an unknown name or
/// a non-positive task count or scenario count.
std::vector<Scenario> Generate(const GeneratorSpec& spec);

}  // namespace mrta::sim
