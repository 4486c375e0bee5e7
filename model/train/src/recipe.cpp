// Recipe files: parsing and the stages' configurations (recipe.h). No LibTorch.
#include "mrta/train/recipe.h"

#include <cctype>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "mrta/sim/numbers.h"

namespace mrta::train {

namespace {

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

bool IsNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; }

bool IsName(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s) {
    if (!IsNameChar(c)) return false;
  }
  return true;
}

/// A finite number in [lo, hi], or false.
bool Number(const std::string& text, double lo, double hi, double* out) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi) return false;
  *out = v;
  return true;
}

bool Whole(const std::string& text, double lo, double hi, double* out) {
  int64_t v = 0;
  if (!sim::ParseWholeNumber(text, static_cast<int64_t>(lo), static_cast<int64_t>(hi), &v).empty()) return false;
  *out = static_cast<double>(v);
  return true;
}

/// Applies one key=value of a [data] section; "" or the problem.
std::string ApplyDataKey(sim::GeneratorSpec* spec, const std::string& key, const std::string& value) {
  double v = 0;
  if (key == "generator") {
    for (const std::string& g : sim::GeneratorNames()) {
      if (g == value) {
        spec->generator = value;
        return "";
      }
    }
    return "generator=" + value + " is not paper, authors or flood";
  }
  if (key == "tasks") return Whole(value, 1, sim::kMaxTasks, &v) ? (spec->tasks = int(v), "") : "tasks must be a whole number within 1.." + std::to_string(sim::kMaxTasks);
  if (key == "count") return Whole(value, 1, 1e6, &v) ? (spec->count = int(v), "") : "count must be a whole number within 1..1000000";
  if (key == "seed") return Whole(value, 0, 9007199254740992.0, &v) ? (spec->seed = uint64_t(v), "") : "seed must be a whole number within 0..2^53";
  if (key == "robots") return Whole(value, 1, sim::kMaxRobots, &v) ? (spec->fleet.robots = int(v), "") : "robots must be a whole number within 1.." + std::to_string(sim::kMaxRobots);
  if (key == "range") return Number(value, 1e-6, 1e6, &v) ? (spec->fleet.rangeKm = v, "") : "range must be a number of km within (0, 1e6]";
  if (key == "capacity") return Whole(value, 1, 1e6, &v) ? (spec->fleet.capacity = int(v), "") : "capacity must be a whole number within 1..1000000";
  if (key == "speed") return Number(value, 1e-6, 1e6, &v) ? (spec->fleet.speedKmh = v, "") : "speed must be a number of km/h within (0, 1e6]";
  if (key == "width") return Number(value, 1e-6, 1e4, &v) ? (spec->widthKm = v, "") : "width must be a number of km within (0, 1e4]";
  if (key == "height") return Number(value, 1e-6, 1e4, &v) ? (spec->heightKm = v, "") : "height must be a number of km within (0, 1e4]";
  if (key == "known") return Number(value, 0, 1, &v) ? (spec->dynamic.knownShare = v, "") : "known must be a share within [0, 1]";
  if (key == "losses") return Number(value, 0, 1000, &v) ? (spec->dynamic.lossesPerMission = v, "") : "losses must be a number of UAVs per mission within [0, 1000]";
  return "unknown data key '" + key + "' (generator, tasks, count, seed, robots, range, capacity, speed, width, height, known, losses)";
}

}  // namespace

Recipe Recipe::Parse(const std::string& text, const std::string& origin) {
  Recipe r;
  r.text = text;
  enum class Section { kNone, kData, kCommon, kStage, kOverride } section = Section::kNone;
  std::set<std::string> names;
  std::istringstream in(text);
  int lineNo = 0;
  auto fail = [&](const std::string& problem) {
    throw std::invalid_argument(origin + ":" + std::to_string(lineNo) + ": " + problem);
  };
  for (std::string raw; std::getline(in, raw);) {
    ++lineNo;
    const std::string line = Trim(raw);
    if (line.empty() || line[0] == '#') continue;
    if (line.front() == '[') {
      if (line.back() != ']') fail("a section header is [data NAME], [common], [stage NAME] or [override]");
      std::istringstream words(line.substr(1, line.size() - 2));
      std::string kind, name, extra;
      words >> kind >> name >> extra;
      if (!extra.empty()) fail("a section header is [data NAME], [common], [stage NAME] or [override]");
      if (kind == "common" || kind == "override") {
        if (!name.empty()) fail("[" + kind + "] takes no name");
        section = kind == "common" ? Section::kCommon : Section::kOverride;
        continue;
      }
      if (kind != "data" && kind != "stage") fail("unknown section [" + kind + "] (data, common, stage, override)");
      if (!IsName(name)) fail("[" + kind + " NAME]: a name of letters, digits, '_' and '-' (at most 64)");
      if (!names.insert(name).second) fail("the name '" + name + "' is used twice");
      if (kind == "data") {
        section = Section::kData;
        r.data.push_back({name, sim::GeneratorSpec{}});
      } else {
        section = Section::kStage;
        r.stages.push_back({name, ""});
      }
      continue;
    }
    const size_t eq = line.find('=');
    if (eq == std::string::npos || eq == 0) fail("'" + line + "' is not key=value");
    const std::string key = Trim(line.substr(0, eq)), value = Trim(line.substr(eq + 1));
    switch (section) {
      case Section::kNone: fail("key=value before any section"); break;
      case Section::kData: {
        const std::string problem = ApplyDataKey(&r.data.back().spec, key, value);
        if (!problem.empty()) fail("[data " + r.data.back().name + "] " + problem);
        break;
      }
      case Section::kCommon: r.common += key + "=" + value + "\n"; break;
      case Section::kStage: r.stages.back().keys += key + "=" + value + "\n"; break;
      case Section::kOverride: r.overrides += key + "=" + value + "\n"; break;
    }
  }
  lineNo = 0;
  if (r.stages.empty()) fail("a recipe needs at least one [stage NAME]");
  // Each dataset as a whole, as sim::Generate will check it (tasks x count, the authors' seed).
  for (const RecipeData& d : r.data) {
    const std::string problem = sim::CheckGeneratorSpec(d.spec);
    if (!problem.empty()) throw std::invalid_argument(origin + ": [data " + d.name + "] " + problem);
  }
  // Every stage's configuration must hold up now, not hours into the run.
  for (size_t i = 0; i < r.stages.size(); ++i) {
    try {
      r.StageConfig(i, "DIR");
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(origin + ": " + e.what());
    }
  }
  return r;
}

std::string Recipe::StageDir(const std::string& dir, const std::string& stage) { return dir + "/" + stage; }
std::string Recipe::DataFile(const std::string& dir, const std::string& data) { return dir + "/data/" + data + ".jsonl"; }

TrainConfig Recipe::StageConfig(size_t i, const std::string& dir) const {
  const RecipeStage& stage = stages.at(i);
  // @NAME: a dataset, or an earlier stage's policy-best.bin.
  auto resolve = [&](const std::string& line) {
    std::string out;
    for (size_t p = 0; p < line.size(); ++p) {
      if (line[p] != '@') {
        out += line[p];
        continue;
      }
      size_t q = p + 1;
      while (q < line.size() && IsNameChar(line[q])) ++q;
      const std::string name = line.substr(p + 1, q - p - 1);
      bool found = false;
      for (const RecipeData& d : data) {
        if (d.name == name) out += DataFile(dir, name), found = true;
      }
      for (size_t s = 0; s < i && !found; ++s) {
        if (stages[s].name == name) out += StageDir(dir, name) + "/policy-best.bin", found = true;
      }
      if (!found) {
        throw std::invalid_argument("[stage " + stage.name + "] " + line + ": @" + name +
                                    " is neither a [data] section nor an earlier stage");
      }
      p = q - 1;
    }
    return out;
  };
  std::string text;
  std::istringstream in(common + stage.keys + overrides);
  for (std::string line; std::getline(in, line);) text += resolve(line) + "\n";
  TrainConfig c;
  const std::string problem = c.Apply(text);
  if (!problem.empty()) throw std::invalid_argument("[stage " + stage.name + "] " + problem);
  return c;
}

}  // namespace mrta::train
