// assets/policies/MANIFEST.json against the files it describes, without flying anything:
// every shipped policy listed, its SHA-256, size and configuration those of the file, the
// validation figures of its provenance epoch those of its training log, its recipe
// there and holding its stage, and its results the means of docs/results/results.csv.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "../test_support.h"
#include "cli/report/evaluate.h"
#include "cli/report/manifest.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/files.h"
#include "mrta/train/metrics.h"
#include "mrta/train/recipe.h"
#include "shipped_policies.h"

namespace mrta::cli::report {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kPolicies = std::string(MRTA_SOURCE_DIR) + "/assets/policies";
const std::string kResultsCsv = std::string(MRTA_SOURCE_DIR) + "/docs/results/results.csv";

Json Manifest() {
  return Json::parse(sim::ReadWholeFile(kPolicies + "/" + kManifestName));
}

/// The manifest's entry of `file`; fails the test if there is not exactly one.
Json Entry(const Json& manifest, const std::string& file) {
  Json found;
  int count = 0;
  for (const Json& e : manifest.at("policies")) {
    if (e.at("file") == file) {
      found = e;
      ++count;
    }
  }
  EXPECT_EQ(count, 1) << file << " listed " << count << " times";
  return found;
}

TEST(Sha256, KnownAnswers) {
  const std::string path = (fs::temp_directory_path() / "mrta_test_sha256.txt").string();
  sim::WriteFileAtomic(path, "abc");
  EXPECT_EQ(Sha256File(path), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  sim::WriteFileAtomic(path, "");
  EXPECT_EQ(Sha256File(path), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  fs::remove(path);
  EXPECT_THROW(Sha256File(path), std::runtime_error);
}

TEST(ShippedManifest, ListsEveryShippedFileAndNoOther) {
  const Json manifest = Manifest();
  std::set<std::string> shipped;
  for (const app::ShippedPolicy& p : app::kShippedPolicies) {
    shipped.insert(std::string(p.role) + ".bin");
    const Json e = Entry(manifest, std::string(p.role) + ".bin");
    EXPECT_EQ(e.value("label", ""), p.label);
    EXPECT_FALSE(e.value("missing", false)) << p.role;
  }
  for (const Json& e : manifest.at("policies")) EXPECT_TRUE(shipped.count(e.at("file"))) << e.at("file");
  // What the report keeps is also what it reads back.
  EXPECT_EQ(ReadProvenance(kPolicies + "/" + kManifestName).size(), shipped.size());
}

TEST(ShippedManifest, Sha256SizeAndModelAreTheFiles) {
  const Json manifest = Manifest();
  for (const app::ShippedPolicy& p : app::kShippedPolicies) {
    const std::string path = kPolicies + "/" + p.role + ".bin";
    const Json e = Entry(manifest, std::string(p.role) + ".bin");
    EXPECT_EQ(e.at("sha256").get<std::string>(), Sha256File(path)) << p.role;
    EXPECT_EQ(e.at("bytes").get<uintmax_t>(), fs::file_size(path)) << p.role;
    // The configuration, as the key=value text the weight file stores.
    std::string text;
    for (const auto& [key, value] : e.at("model").items()) {
      text += key + "=" + (value.is_string() ? value.get<std::string>() : value.dump()) + "\n";
    }
    const infer::WeightFile w = infer::WeightFile::Read(path);
    infer::ModelConfig listed;
    ASSERT_EQ(listed.FromText(text), "") << p.role;
    EXPECT_EQ(listed.ToText(), w.config.ToText()) << p.role;
    EXPECT_EQ(e.at("parameters").at("total").get<int64_t>(), w.ParameterCounts().back().second) << p.role;
  }
}

TEST(ShippedManifest, ValidationFiguresAreTheLogsAtTheProvenanceEpoch) {
  const Json manifest = Manifest();
  for (const app::ShippedPolicy& p : app::kShippedPolicies) {
    const Json e = Entry(manifest, std::string(p.role) + ".bin");
    const Json& prov = e.at("provenance");
    ASSERT_TRUE(prov.at("epoch").is_number_integer()) << p.role << ": no provenance epoch";
    const int epoch = prov.at("epoch");
    const Json& v = e.at("validation");
    ASSERT_TRUE(v.is_object()) << p.role;
    EXPECT_EQ(v.at("log"), std::string(p.role) + ".metrics.jsonl");
    EXPECT_EQ(v.at("epoch"), epoch);
    // The epoch's line in the log (the last one, should a resumed run have logged it twice).
    const train::EpochMetrics* line = nullptr;
    const std::vector<train::Metric> log = train::ReadMetricsFile(kPolicies + "/" + p.role + ".metrics.jsonl");
    for (const train::Metric& m : log) {
      if (m.IsEpoch() && m.epoch.epoch == epoch) line = &m.epoch;
    }
    ASSERT_NE(line, nullptr) << p.role << ": epoch " << epoch << " is not in its log";
    EXPECT_DOUBLE_EQ(v.at("cost").get<double>(), line->validationCost) << p.role;
    EXPECT_DOUBLE_EQ(v.at("completion_pct").get<double>(), line->validationCompletion) << p.role;
  }
}

TEST(ShippedManifest, RecipeHoldsTheStage) {
  const Json manifest = Manifest();
  for (const app::ShippedPolicy& p : app::kShippedPolicies) {
    const Json entry = Entry(manifest, std::string(p.role) + ".bin");
    const Json& prov = entry.at("provenance");
    const std::string recipe = prov.at("recipe");
    EXPECT_EQ(recipe, std::string("recipes/") + p.role + ".recipe");
    const std::string path = kPolicies + "/" + recipe;
    ASSERT_TRUE(fs::is_regular_file(path)) << p.role << ": " << recipe << " is not in assets/policies";
    ASSERT_TRUE(prov.at("stage").is_string()) << p.role << ": no stage of " << recipe << " named";
    const train::Recipe r = train::Recipe::Parse(sim::ReadWholeFile(path), path);
    bool found = false;
    for (const train::RecipeStage& s : r.stages) found = found || s.name == prov.at("stage");
    EXPECT_TRUE(found) << p.role << ": stage " << prov.at("stage") << " is not in " << recipe;
  }
}

/// Per (tasks, robots, policy) of results.csv: missions, sum of costs, sum of completion
/// %, missions with every task completed.
struct CsvTotals {
  int missions = 0;
  double cost = 0.0, completionPct = 0.0;
  int complete = 0;
};

/// The fields of a CSV line; quoted fields (policy labels hold commas) unquoted.
std::vector<std::string> CsvFields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

TEST(ShippedManifest, ResultsAreTheMeansOfResultsCsv) {
  const std::vector<std::string> lines = test::Lines(kResultsCsv);
  ASSERT_FALSE(lines.empty()) << kResultsCsv;
  ASSERT_EQ(lines[0], "tasks,robots,policy,scenario,cost,completed,completion_pct,distance_km,decisions");
  std::map<std::tuple<int, int, std::string>, CsvTotals> totals;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> f = CsvFields(lines[i]);
    ASSERT_EQ(f.size(), 9u) << lines[i];
    const int tasks = std::stoi(f[0]), completed = std::stoi(f[5]);
    CsvTotals& t = totals[{tasks, std::stoi(f[1]), f[2]}];
    ++t.missions;
    t.cost += std::stod(f[4]);
    t.completionPct += 100.0 * completed / tasks;
    t.complete += completed == tasks;
  }
  const Json manifest = Manifest();
  const int scenarios = manifest.at("results_on").at("scenarios");
  for (const app::ShippedPolicy& p : app::kShippedPolicies) {
    const Json e = Entry(manifest, std::string(p.role) + ".bin");
    std::set<std::pair<int, int>> listed;
    for (const Json& r : e.at("results")) {
      const int tasks = r.at("tasks"), robots = r.at("robots");
      listed.insert({tasks, robots});
      const auto it = totals.find({tasks, robots, p.label});
      const std::string where = std::string(p.label) + " " + std::to_string(tasks) + "x" + std::to_string(robots);
      if (r.contains("not_flown")) {
        EXPECT_EQ(it, totals.end()) << where << " is not flown in the manifest but is in results.csv";
        continue;
      }
      ASSERT_NE(it, totals.end()) << where << " is not in results.csv";
      const CsvTotals& t = it->second;
      EXPECT_EQ(r.at("missions").get<int>(), t.missions) << where;
      EXPECT_EQ(t.missions, scenarios) << where;
      // The CSV rounds each cost to 1e-6 and the manifest its mean: 1e-6 covers both.
      EXPECT_NEAR(r.at("mean_cost").get<double>(), t.cost / t.missions, 1e-6) << where;
      EXPECT_NEAR(r.at("mean_completion_pct").get<double>(), t.completionPct / t.missions, 1e-4) << where;
      EXPECT_EQ(r.at("complete_missions").get<int>(), t.complete) << where;
    }
    // Every setting of the report, and none the CSV lacks.
    for (const Setting& s : ReportSettings()) EXPECT_TRUE(listed.count({s.tasks, s.robots})) << p.label << " " << s.tasks << "x" << s.robots;
    for (const auto& [key, t] : totals) {
      if (std::get<2>(key) == p.label) {
        EXPECT_TRUE(listed.count({std::get<0>(key), std::get<1>(key)})) << p.label << " " << std::get<0>(key) << "x" << std::get<1>(key);
      }
    }
  }
}

}  // namespace
}  // namespace mrta::cli::report
