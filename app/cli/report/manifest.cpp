// MANIFEST.json (manifest.h): SHA-256, reading the provenance, checking and writing.
#include "cli/report/manifest.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "cli/report/figures.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/files.h"
#include "mrta/train/recipe.h"
#include "shipped_policies.h"

namespace mrta::cli::report {

namespace {

namespace fs = std::filesystem;
/// Keys in the order written, so that the file reads top-down and diffs stay small.
using Json = nlohmann::ordered_json;

bool IsShipped(const std::string& file) {
  return std::any_of(app::kShippedPolicies.begin(), app::kShippedPolicies.end(),
                     [&](const app::ShippedPolicy& p) { return file == std::string(p.role) + ".bin"; });
}

/// The epoch line `epoch` of a training log (its last one, as the learning curves count it).
std::optional<train::EpochMetrics> EpochOf(const std::string& metricsPath, int epoch) {
  for (const LearningEpoch& e : ReadLearning(metricsPath)) {
    if (e.metrics.epoch == epoch) return e.metrics;
  }
  return std::nullopt;
}

/// `v` to `decimals` places: the precision of results.csv, so that the manifest's means
/// are what a reader of the CSV computes.
double Rounded(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

/// A weight file's configuration (ModelConfig::ToText's key=value lines) as an object:
/// numbers as numbers, names as strings.
Json ConfigJson(const infer::ModelConfig& config) {
  Json out = Json::object();
  const std::string text = config.ToText();
  for (size_t at = 0; at < text.size();) {
    const size_t end = std::min(text.find('\n', at), text.size());
    const std::string line = text.substr(at, end - at);
    at = end + 1;
    const size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    char* stop = nullptr;
    const long whole = std::strtol(value.c_str(), &stop, 10);
    if (!value.empty() && *stop == '\0') {
      out[key] = whole;
      continue;
    }
    const double real = std::strtod(value.c_str(), &stop);
    if (!value.empty() && *stop == '\0') {
      out[key] = real;
    } else {
      out[key] = value;
    }
  }
  return out;
}

Json ProvenanceJson(const Provenance& p) {
  Json out = Json::object();
  out["recipe"] = p.recipe;
  out["stage"] = p.stage.empty() ? Json(nullptr) : Json(p.stage);
  out["epoch"] = p.epoch < 0 ? Json(nullptr) : Json(p.epoch);
  out["note"] = p.note;
  return out;
}

/// The validation figures of the file's epoch in its log; null without a log or an epoch.
Json ValidationJson(const NetworkFile& n, int epoch) {
  if (!n.metricsPresent || epoch < 0) return nullptr;
  const std::vector<LearningEpoch> epochs = ReadLearning(n.metricsPath);
  const LearningEpoch* at = nullptr;
  const LearningEpoch* best = nullptr;
  for (const LearningEpoch& e : epochs) {
    if (e.metrics.epoch == epoch) at = &e;
    if (!best || e.metrics.validationCost < best->metrics.validationCost) best = &e;
  }
  if (!at) return nullptr;  // Prepare() has checked it is there
  Json out = Json::object();
  out["log"] = fs::path(n.metricsPath).filename().string();
  out["epoch"] = epoch;
  out["cost"] = at->metrics.validationCost;
  out["completion_pct"] = at->metrics.validationCompletion;
  out["log_epochs"] = epochs.size();
  out["log_best_epoch"] = best->metrics.epoch;
  return out;
}

/// The greedy results of `c` on every setting of the report.
Json ResultsJson(Evaluator& eval, const Candidate& c) {
  Json out = Json::array();
  for (const Setting& s : ReportSettings()) {
    const Evaluator::Result& r = eval.Get(s, c);
    Json row = Json::object();
    row["tasks"] = s.tasks;
    row["robots"] = s.robots;
    if (!r.ran) {
      row["not_flown"] = r.why;
    } else {
      row["missions"] = r.summary.missions;
      row["mean_cost"] = Rounded(r.summary.meanCost, 6);
      row["mean_completion_pct"] = Rounded(r.summary.meanCompletionPct, 4);
      row["complete_missions"] = r.summary.fullyCompleted;
    }
    out.push_back(row);
  }
  return out;
}

}  // namespace

std::string Sha256File(const std::string& path) {
  // The policy files hashed are weight files: regular files, bounded as the reader's.
  const std::string bytes = sim::ReadWholeFile(path, {sim::kMaxWeightFileBytes, sim::Pipes::kRefuse, "weight file"});
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("SHA-256: OpenSSL cannot start a digest");
  }
  if (EVP_DigestUpdate(ctx.get(), bytes.data(), bytes.size()) != 1) throw std::runtime_error("SHA-256: OpenSSL failed on " + path);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (EVP_DigestFinal_ex(ctx.get(), digest, &size) != 1) throw std::runtime_error("SHA-256: OpenSSL failed on " + path);
  std::string hex;
  char byte[3];
  for (unsigned int i = 0; i < size; ++i) {
    std::snprintf(byte, sizeof byte, "%02x", digest[i]);
    hex += byte;
  }
  return hex;
}

std::map<std::string, Provenance> ReadProvenance(const std::string& path) {
  std::map<std::string, Provenance> out;
  if (!fs::exists(path)) return out;
  const auto fail = [&](const std::string& problem) { throw std::runtime_error(path + ": " + problem); };
  const Json j = Json::parse(sim::ReadWholeFile(path), nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail("not a JSON object");
  const auto policies = j.find("policies");
  if (policies == j.end() || !policies->is_array()) fail("no \"policies\" array");
  for (const Json& entry : *policies) {
    const auto file = entry.is_object() ? entry.find("file") : entry.end();
    if (!entry.is_object() || file == entry.end() || !file->is_string()) fail("an entry without a \"file\" name");
    const std::string name = file->get<std::string>();
    if (!IsShipped(name)) fail(name + " is not a shipped policy (app/shipped_policies.h)");
    if (out.count(name)) fail(name + " is listed twice");
    Provenance p;
    const auto prov = entry.find("provenance");
    if (prov != entry.end() && !prov->is_null()) {
      if (!prov->is_object()) fail(name + ": \"provenance\" is not an object");
      for (const auto& [key, value] : prov->items()) {
        const std::string where = name + ": provenance \"" + key + "\"";
        if (key == "recipe" || key == "note") {
          if (!value.is_string()) fail(where + " must be a string");
          (key == "recipe" ? p.recipe : p.note) = value.get<std::string>();
        } else if (key == "stage") {
          if (!value.is_null() && !value.is_string()) fail(where + " must be a stage name or null");
          p.stage = value.is_null() ? "" : value.get<std::string>();
        } else if (key == "epoch") {
          if (!value.is_null() && !(value.is_number_integer() && value.get<int64_t>() >= 0 && value.get<int64_t>() < 1000000)) {
            fail(where + " must be a whole number >= 0 or null");
          }
          p.epoch = value.is_null() ? -1 : value.get<int>();
        } else {
          fail(where + " is unknown (recipe, stage, epoch, note)");
        }
      }
    }
    out[name] = p;
  }
  return out;
}

Manifest Manifest::Prepare(const std::string& path, const ReportOptions& opt, const std::vector<NetworkFile>& networks) {
  Manifest m;
  m.m_path = path;
  m.m_opt = &opt;
  m.m_networks = networks;
  m.m_provenance = ReadProvenance(path);
  for (const NetworkFile& n : networks) {
    const std::string file = n.role + ".bin";
    const std::string where = path + ": " + file;
    if (!m.m_provenance.count(file)) {
      m.m_provenance[file].recipe = "recipes/" + n.role + ".recipe";
      if (n.present) std::fprintf(stderr, "mrta report: %s is new: recipes/%s.recipe assumed\n", where.c_str(), n.role.c_str());
    }
    Provenance& p = m.m_provenance[file];
    // A recipe that is there must hold the stage; without one, its last (what it ships).
    const std::string recipePath = opt.policies + "/" + p.recipe;
    if (!p.recipe.empty() && fs::is_regular_file(recipePath)) {
      train::Recipe recipe;
      try {
        recipe = train::Recipe::Parse(sim::ReadWholeFile(recipePath, {sim::kMaxTextFileBytes, sim::Pipes::kRefuse, "recipe"}), recipePath);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(e.what());
      }
      std::string names;
      for (const train::RecipeStage& s : recipe.stages) names += (names.empty() ? "" : ", ") + s.name;
      if (p.stage.empty()) {
        p.stage = recipe.stages.back().name;
      } else if (std::none_of(recipe.stages.begin(), recipe.stages.end(),
                              [&](const train::RecipeStage& s) { return s.name == p.stage; })) {
        throw std::runtime_error(where + ": stage '" + p.stage + "' is not one of " + recipePath + " (" + names + ")");
      }
    }
    if (p.epoch >= 0 && n.metricsPresent && !EpochOf(n.metricsPath, p.epoch)) {
      throw std::runtime_error(where + ": its epoch " + std::to_string(p.epoch) + " is not in " + n.metricsPath);
    }
    if (n.present && p.epoch < 0) {
      std::fprintf(stderr, "mrta report: %s: no provenance epoch, so no validation figures (edit the file)\n",
                   where.c_str());
    }
  }
  return m;
}

void Manifest::Write(Evaluator& eval, const std::vector<Candidate>& greedy) const {
  const ReportOptions& opt = *m_opt;
  Json j = Json::object();
  j["about"] = "Written by `mrta report` (app/cli/report/manifest.h) next to the policies it read: every field "
               "is regenerated from the files, their training logs and the report's evaluation, except each "
               "entry's \"provenance\", which is kept as found (edit it by hand). Paths are relative to this "
               "folder. Checked by tests/cli/test_manifest.cpp.";
  Json on = Json::object();
  on["data"] = "the authors' test sets (their generator, numpy seed 1234)";
  on["scenarios"] = opt.scenarios;
  on["rules"] = "paper";
  on["decoding"] = "greedy";
  on["per_mission"] = opt.out + "/results.csv";
  j["results_on"] = on;
  Json list = Json::array();
  for (const NetworkFile& n : m_networks) {
    const std::string file = n.role + ".bin";
    const Provenance& p = m_provenance.at(file);
    Json e = Json::object();
    e["file"] = file;
    e["label"] = n.label;
    if (!n.present) {
      e["missing"] = true;
      e["provenance"] = ProvenanceJson(p);
      list.push_back(e);
      continue;
    }
    const infer::WeightFile weights = infer::WeightFile::Read(n.path);
    e["bytes"] = fs::file_size(n.path);
    e["sha256"] = Sha256File(n.path);
    e["model"] = ConfigJson(weights.config);
    Json parameters = Json::object();
    for (const auto& [block, count] : weights.ParameterCounts()) parameters[block] = count;
    e["parameters"] = parameters;
    e["provenance"] = ProvenanceJson(p);
    e["validation"] = ValidationJson(n, p.epoch);
    const auto c = std::find_if(greedy.begin(), greedy.end(),
                                [&](const Candidate& g) { return g.network && g.network->role == n.role; });
    if (c == greedy.end()) throw std::logic_error("manifest: no greedy candidate for " + file);
    e["results"] = ResultsJson(eval, *c);
    list.push_back(e);
  }
  j["policies"] = list;
  sim::WriteFileAtomic(m_path, j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
}

}  // namespace mrta::cli::report
