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

/// The dynamic suffix of a label: "-k50-l1" (percent known at the start, losses per mission).
std::string DynamicSuffix(const DynamicSpec& d) {
  if (d.Static()) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "-k%d-l%g", static_cast<int>(std::lround(d.knownShare * 100)), d.lossesPerMission);
  return buf;
}

/// The stream of a scenario's dynamic part, apart from its static part's.
Rng DynamicStream(const GeneratorSpec& spec, int index) {
  return Rng::ForStream(spec.seed ^ 0xD7A11C5E5ull, static_cast<uint64_t>(index));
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
    if (!spec.dynamic.Static()) {
      // No flood front here: an unknown task is reported at a uniform share of its deadline.
      Rng dyn = DynamicStream(spec, s);
      std::vector<double> report(sc.tasks.size());
      for (size_t k = 0; k < report.size(); ++k) report[k] = dyn.Uniform() * sc.tasks[k].deadlineH;
      AddDynamics(&sc, spec.dynamic, dyn, report);
      sc.name += DynamicSuffix(spec.dynamic);
    }
    out.push_back(std::move(sc));
  }
  return out;
}

void AddDynamics(Scenario* sc, const DynamicSpec& d, Rng& rng, const std::vector<double>& reportH) {
  for (size_t k = 0; k < sc->tasks.size(); ++k) {
    Task& t = sc->tasks[k];
    const bool unknown = rng.Uniform() >= d.knownShare;
    if (unknown) t.releaseH = std::clamp(reportH[k], 0.0, std::max(0.0, t.deadlineH - kReportLeadH));
  }
  const int robots = sc->fleet.robots;
  const double p = robots > 0 ? std::min(1.0, d.lossesPerMission / robots) : 0.0;
  for (int r = 0; r < robots; ++r) {
    const bool lost = rng.Uniform() < p;
    const double at = rng.Uniform();
    if (lost) sc->losses.push_back({r, at});
  }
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

struct River {
  double px[kRiverPoints];
  double py[kRiverPoints];

  /// Distance from (x, y) to the river polyline, km.
  double Distance(double x, double y) const {
    double best = 1e300;
    for (int i = 0; i + 1 < kRiverPoints; ++i) {
      const double ax = px[i], ay = py[i], bx = px[i + 1] - ax, by = py[i + 1] - ay;
      double u = ((x - ax) * bx + (y - ay) * by) / (bx * bx + by * by);
      u = std::clamp(u, 0.0, 1.0);
      const double dx = x - (ax + u * bx), dy = y - (ay + u * by);
      best = std::min(best, dx * dx + dy * dy);
    }
    return std::sqrt(best);
  }

  /// The river's y at horizontal position x (linear between control points).
  double YAt(double x) const {
    for (int i = 0; i + 1 < kRiverPoints; ++i) {
      if (x <= px[i + 1] || i + 2 == kRiverPoints) {
        const double u = std::clamp((x - px[i]) / (px[i + 1] - px[i]), 0.0, 1.0);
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

namespace {

/// ParseGeneratedName without a dynamic suffix.
bool ParseStaticName(const std::string& name, std::string* generator, int* tasks, uint64_t* seed, int* index) {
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

}  // namespace

bool ParseGeneratedName(const std::string& name, std::string* generator, int* tasks, uint64_t* seed,
                        int* index, DynamicSpec* dynamic) {
  // A dynamic variant's suffix "-kK-lL" first.
  DynamicSpec dyn;
  std::string base = name;
  const size_t k = name.rfind("-k");
  if (k != std::string::npos) {
    int percent = 0, used = 0;
    double losses = 0;
    if (std::sscanf(name.c_str() + k, "-k%d-l%lf%n", &percent, &losses, &used) == 2 &&
        k + used == name.size() && percent >= 0 && percent <= 100 && losses >= 0) {
      dyn.knownShare = percent / 100.0;
      dyn.lossesPerMission = losses;
      base = name.substr(0, k);
    }
  }
  if (dynamic) *dynamic = dyn;
  return ParseStaticName(base, generator, tasks, seed, index);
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
    std::vector<double> water;  // per victim: when the water reaches them, hours
    water.reserve(spec.tasks);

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
        do {
          t.x = rng.Uniform() * w;
          t.y = rng.Uniform() * h;
        } while (river.Distance(t.x, t.y) > plain);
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
      water.push_back(waterH);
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
    if (!spec.dynamic.Static()) {
      // Victims not known at the start call when the water reaches them.
      Rng dyn = DynamicStream(spec, s);
      AddDynamics(&sc, spec.dynamic, dyn, water);
      sc.name += DynamicSuffix(spec.dynamic);
    }
    out.push_back(std::move(sc));
  }
  return out;
}

std::vector<Scenario> Generate(const GeneratorSpec& spec) {
  if (spec.tasks < 1) throw std::invalid_argument("--tasks must be >= 1");
  if (spec.count < 1) throw std::invalid_argument("--count must be >= 1");
  if (!(spec.dynamic.knownShare >= 0 && spec.dynamic.knownShare <= 1)) {
    throw std::invalid_argument("the share of victims known at the start must be within 0..1");
  }
  if (!(spec.dynamic.lossesPerMission >= 0 && spec.dynamic.lossesPerMission <= 1e6)) {
    throw std::invalid_argument("the losses per mission must be within 0..1e6");
  }
  if (spec.generator == "paper") return GeneratePaper(spec);
  if (spec.generator == "authors") {
    if (!spec.dynamic.Static()) throw std::invalid_argument("the authors generator has no dynamic variant");
    return GenerateAuthors(spec);
  }
  if (spec.generator == "flood") return GenerateFlood(spec);
  throw std::invalid_argument("unknown generator '" + spec.generator +
                              "' (expected paper, authors or flood)");
}

}  // namespace mrta::sim
