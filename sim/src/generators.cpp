#include "mrta/sim/generators.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "mrta/sim/rng.h"

namespace mrta::sim {

namespace {

std::string Label(const char* kind, int tasks, uint64_t seed, int index, bool withSeed) {
  char buf[96];
  if (withSeed) {
    std::snprintf(buf, sizeof buf, "%s-%d-s%llu-%03d", kind, tasks,
                  static_cast<unsigned long long>(seed), index);
  } else {
    std::snprintf(buf, sizeof buf, "%s-%d-%03d", kind, tasks, index);
  }
  return buf;
}

Scenario Blank(const GeneratorSpec& spec) {
  Scenario s;
  s.widthKm = spec.widthKm;
  s.heightKm = spec.heightKm;
  s.fleet = spec.fleet;
  s.tasks.resize(spec.tasks);
  return s;
}

}  // namespace

std::vector<std::string> GeneratorNames() { return {"paper", "authors", "flood"}; }

std::vector<Scenario> GeneratePaper(const GeneratorSpec& spec) {
  std::vector<Scenario> out;
  out.reserve(spec.count);
  for (int s = 0; s < spec.count; ++s) {
    Rng rng = Rng::ForStream(spec.seed, static_cast<uint64_t>(s));
    Scenario sc = Blank(spec);
    sc.name = Label("paper", spec.tasks, spec.seed, s, true);
    sc.depotX = rng.Uniform() * spec.widthKm;
    sc.depotY = rng.Uniform() * spec.heightKm;
    for (Task& t : sc.tasks) {
      t.x = rng.Uniform() * spec.widthKm;
      t.y = rng.Uniform() * spec.heightKm;
      t.deadlineH = 0.1 + 0.9 * rng.Uniform();
    }
    out.push_back(std::move(sc));
  }
  return out;
}

std::vector<Scenario> GenerateAuthors(const GeneratorSpec& spec) {
  // np.random.seed(seed); depots = rand(S, 2); locs = rand(S, N, 2); t = 0.1 + 0.9 rand(S, N).
  NumpyLegacyRng rng(static_cast<uint32_t>(spec.seed));
  std::vector<Scenario> out(spec.count, Blank(spec));
  const bool standard = spec.seed == 1234;
  for (int s = 0; s < spec.count; ++s) {
    out[s].name = Label("authors", spec.tasks, spec.seed, s, !standard);
    out[s].depotX = rng.RandomSample() * spec.widthKm;
    out[s].depotY = rng.RandomSample() * spec.heightKm;
  }
  for (Scenario& sc : out) {
    for (Task& t : sc.tasks) {
      t.x = rng.RandomSample() * spec.widthKm;
      t.y = rng.RandomSample() * spec.heightKm;
    }
  }
  for (Scenario& sc : out) {
    for (Task& t : sc.tasks) t.deadlineH = 0.1 + 0.9 * rng.RandomSample();
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Flood generator. Parameters (fractions of the area's height unless noted) are
// documented in docs/scenarios.md; they are constants here so that a seed names a scenario.
namespace flood {

constexpr int kRiverPoints = 6;            // control points of the river polyline, left to right
constexpr double kRiverBand = 0.30;        // river's mean y lies in the middle 30 % of the area
constexpr double kRiverWiggle = 0.12;      // vertical spread of the control points
constexpr double kPlainWidth = 0.28;       // the flood plain reaches this far from the river
constexpr double kWaterSpeedKmh = 0.55;    // how fast the water front advances (km/h)
constexpr double kClusterSigma = 0.035;    // neighbourhood spread (km, per coordinate)
constexpr int kTasksPerCluster = 22;       // one neighbourhood per this many victims
constexpr double kScattered = 0.15;        // share of victims scattered over the plain
constexpr double kHoldOutMinH = 0.05;      // a victim holds out this long after the water comes...
constexpr double kHoldOutMaxH = 0.35;      // ...at most this long
constexpr double kDryMargin = 0.06;        // the depot stands at least this far beyond the plain
constexpr int kDepotCandidates = 64;
// Draws of a scattered victim before it is put on the river: the plain covers at least a
// quarter of any area, so 1000 misses (probability below 1e-120) never happen to a valid
// spec; the bound only keeps a degenerate one from looping.
constexpr int kScatterTries = 1000;

struct River {
  double px[kRiverPoints];
  double py[kRiverPoints];

  /// Distance from (x, y) to the river polyline, km.
  double Distance(double x, double y) const {
    double best = 1e300;
    for (int i = 0; i + 1 < kRiverPoints; ++i) {
      const double ax = px[i], ay = py[i], bx = px[i + 1] - ax, by = py[i + 1] - ay;
      const double length2 = bx * bx + by * by;  // 0 only for a degenerate (tiny) area
      const double u = length2 > 0 ? std::clamp(((x - ax) * bx + (y - ay) * by) / length2, 0.0, 1.0) : 0.0;
      const double dx = x - (ax + u * bx), dy = y - (ay + u * by);
      best = std::min(best, dx * dx + dy * dy);
    }
    return std::sqrt(best);
  }

  /// The river's y at horizontal position x (linear between control points).
  double YAt(double x) const {
    for (int i = 0; i + 1 < kRiverPoints; ++i) {
      if (x <= px[i + 1] || i + 2 == kRiverPoints) {
        const double span = px[i + 1] - px[i];  // 0 only for a degenerate (tiny) area
        const double u = span > 0 ? std::clamp((x - px[i]) / span, 0.0, 1.0) : 0.0;
        return py[i] + u * (py[i + 1] - py[i]);
      }
    }
    return py[kRiverPoints - 1];
  }
};

/// The river: a polyline across the area with its mean in the middle band. The first
/// draws of a scenario's stream, so FloodRiver() can redraw it alone.
River DrawRiver(Rng& rng, double w, double h) {
  River river;
  const double meanY = h * (0.5 + kRiverBand * (rng.Uniform() - 0.5));
  for (int i = 0; i < kRiverPoints; ++i) {
    river.px[i] = w * i / (kRiverPoints - 1);
    river.py[i] = std::clamp(meanY + h * kRiverWiggle * (2 * rng.Uniform() - 1), 0.05 * h, 0.95 * h);
  }
  return river;
}

Rng ScenarioStream(const GeneratorSpec& spec, int index) {
  return Rng::ForStream(spec.seed ^ 0xF100D5EEDull, static_cast<uint64_t>(index));
}

}  // namespace flood

FloodGeography FloodRiver(const GeneratorSpec& spec, int index) {
  using namespace flood;
  Rng rng = ScenarioStream(spec, index);
  const River river = DrawRiver(rng, spec.widthKm, spec.heightKm);
  FloodGeography g;
  g.riverX.assign(river.px, river.px + kRiverPoints);
  g.riverY.assign(river.py, river.py + kRiverPoints);
  g.plainKm = kPlainWidth * spec.heightKm;
  return g;
}

bool ParseGeneratedName(const std::string& name, std::string* generator, int* tasks, uint64_t* seed,
                        int* index) {
  char kind[16] = {0};
  int n = 0, i = 0, used = 0;
  unsigned long long sd = 0;
  if (std::sscanf(name.c_str(), "%15[a-z]-%d-s%llu-%d%n", kind, &n, &sd, &i, &used) == 4 &&
      used == static_cast<int>(name.size())) {
  } else if (std::sscanf(name.c_str(), "%15[a-z]-%d-%d%n", kind, &n, &i, &used) == 3 &&
             used == static_cast<int>(name.size()) && std::string(kind) == "authors") {
    sd = 1234;
  } else {
    return false;
  }
  const std::string k = kind;
  if (k != "paper" && k != "authors" && k != "flood") return false;
  *generator = k;
  *tasks = n;
  *seed = sd;
  *index = i;
  return true;
}

std::vector<Scenario> GenerateFlood(const GeneratorSpec& spec) {
  using namespace flood;
  const double w = spec.widthKm, h = spec.heightKm;
  std::vector<Scenario> out;
  out.reserve(spec.count);
  for (int s = 0; s < spec.count; ++s) {
    Rng rng = ScenarioStream(spec, s);
    Scenario sc = Blank(spec);
    sc.name = Label("flood", spec.tasks, spec.seed, s, true);

    const River river = DrawRiver(rng, w, h);
    const double plain = kPlainWidth * h;

    // Neighbourhoods: centres on the flood plain on either bank, each with its own
    // ground level (water reaches low ground sooner) and resilience.
    const int clusters = std::max(2, (spec.tasks + kTasksPerCluster - 1) / kTasksPerCluster);
    std::vector<double> cx(clusters), cy(clusters), lowness(clusters);
    for (int c = 0; c < clusters; ++c) {
      cx[c] = w * (0.05 + 0.9 * rng.Uniform());
      const double side = rng.Uniform() < 0.5 ? -1.0 : 1.0;
      cy[c] = std::clamp(river.YAt(cx[c]) + side * plain * (0.1 + 0.8 * rng.Uniform()), 0.0, h);
      lowness[c] = 0.6 + 0.8 * rng.Uniform();
    }

    for (Task& t : sc.tasks) {
      double factor;
      if (rng.Uniform() < kScattered) {
        // Scattered victim anywhere on the plain (rejection sampling).
        int tries = 0;
        do {
          t.x = rng.Uniform() * w;
          t.y = rng.Uniform() * h;
        } while (river.Distance(t.x, t.y) > plain && ++tries < kScatterTries);
        if (tries == kScatterTries) t.y = river.YAt(t.x);
        factor = 0.6 + 0.8 * rng.Uniform();
      } else {
        const int c = static_cast<int>(rng.Below(static_cast<uint64_t>(clusters)));
        t.x = std::clamp(cx[c] + kClusterSigma * rng.ApproxNormal(), 0.0, w);
        t.y = std::clamp(cy[c] + kClusterSigma * rng.ApproxNormal(), 0.0, h);
        factor = lowness[c];
      }
      // Water reaches the victim after distance / front speed, scaled by the ground
      // level; the victim then holds out for a while.
      const double waterH = river.Distance(t.x, t.y) / kWaterSpeedKmh * factor;
      const double holdH = kHoldOutMinH + (kHoldOutMaxH - kHoldOutMinH) * rng.Uniform();
      t.deadlineH = std::clamp(waterH + holdH, 0.1, 0.999);
    }

    // Depot: on dry ground beyond the plain, the candidate with the shortest mean
    // distance to the victims (falls back to the driest candidate if none is dry).
    double bestScore = 1e300, bestDry = -1.0;
    double dryX = 0, dryY = 0;
    bool found = false;
    for (int i = 0; i < kDepotCandidates; ++i) {
      const double x = rng.Uniform() * w, y = rng.Uniform() * h;
      const double dist = river.Distance(x, y);
      if (dist > bestDry) bestDry = dist, dryX = x, dryY = y;
      if (dist < plain + kDryMargin * h) continue;
      double sum = 0;
      for (const Task& t : sc.tasks) {
        const double dx = t.x - x, dy = t.y - y;
        sum += std::sqrt(dx * dx + dy * dy);
      }
      if (sum < bestScore) bestScore = sum, sc.depotX = x, sc.depotY = y, found = true;
    }
    if (!found) sc.depotX = dryX, sc.depotY = dryY;
    out.push_back(std::move(sc));
  }
  return out;
}

std::string CheckGeneratorSpec(const GeneratorSpec& spec) {
  const std::vector<std::string> names = GeneratorNames();
  if (std::find(names.begin(), names.end(), spec.generator) == names.end()) {
    return "generator: unknown generator '" + spec.generator + "' (expected paper, authors or flood)";
  }
  if (spec.tasks < 1 || spec.tasks > kMaxTasks) {
    return "tasks: must be in 1.." + std::to_string(kMaxTasks) + ", got " + std::to_string(spec.tasks);
  }
  if (spec.count < 1) return "count: must be >= 1, got " + std::to_string(spec.count);
  if (static_cast<double>(spec.tasks) * spec.count > kMaxGeneratedTasks) {
    return "count: tasks x count is at most 5e7 per set (" + std::to_string(spec.tasks) + " x " +
           std::to_string(spec.count) + "); generate several sets";
  }
  if (spec.generator == "authors" && spec.seed > 0xFFFFFFFFull) {
    return "seed: the authors generator takes numpy's 32-bit seed (< 2^32), got " + std::to_string(spec.seed);
  }
  // The fleet and the area as a scenario's fields: one valid task in the middle shows
  // only their problems (the task's own checks pass wherever the area is valid).
  Scenario probe;
  probe.widthKm = spec.widthKm;
  probe.heightKm = spec.heightKm;
  probe.depotX = spec.widthKm / 2;
  probe.depotY = spec.heightKm / 2;
  probe.fleet = spec.fleet;
  probe.tasks.push_back({probe.depotX, probe.depotY, 0.5});
  static const std::pair<const char*, const char*> kFields[] = {
      {"area[0]", "width"}, {"area[1]", "height"}, {"fleet.robots", "robots"}, {"fleet.range", "range"},
      {"fleet.capacity", "capacity"}, {"fleet.speed", "speed"}};
  for (const ScenarioIssue& issue : Validate(probe)) {
    if (issue.severity != ScenarioIssue::Severity::kError) continue;
    for (const auto& [field, option] : kFields) {
      if (issue.field == field) return std::string(option) + ": " + issue.message;
    }
  }
  return "";
}

std::vector<Scenario> Generate(const GeneratorSpec& spec) {
  const std::string problem = CheckGeneratorSpec(spec);
  if (!problem.empty()) throw std::invalid_argument(problem);
  if (spec.generator == "paper") return GeneratePaper(spec);
  if (spec.generator == "authors") return GenerateAuthors(spec);
  if (spec.generator == "flood") return GenerateFlood(spec);
  throw std::invalid_argument("unknown generator '" + spec.generator +
                              "' (expected paper, authors or flood)");
}

}  // namespace mrta::sim
