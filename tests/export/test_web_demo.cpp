// Static web demos (app/export/web_demo.h): the folder holds the site's files, the one
// weight file and the scenario, and a manifest that opens the page on that mission; a
// missing site, a missing weight file, a bad index and a folder of other files are refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "export/web_demo.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/generators.h"

namespace mrta::exporter {
namespace {

namespace fs = std::filesystem;

/// A scratch folder with a stand-in site (the files a demo copies) and a weight file.
struct Scratch {
  fs::path root = fs::temp_directory_path() / ("mrta-web-demo-" + std::to_string(::getpid()));
  fs::path site = root / "site", weights = root / "runs" / "my-policy.bin";
  Scratch() {
    fs::remove_all(root);
    for (const char* f : {"index.html", "mrta-page.js", "mrta-studio.js", "mrta-studio.wasm", "fonts/DejaVuSans.ttf"}) {
      fs::create_directories((site / f).parent_path());
      std::ofstream(site / f) << f;
    }
    fs::create_directories(weights.parent_path());
    std::ofstream(weights) << "weights";
  }
  ~Scratch() { fs::remove_all(root); }
};

std::vector<sim::Scenario> Dataset(int count) {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = 20;
  spec.fleet.robots = 3;
  spec.count = count;
  return sim::Generate(spec);
}

WebDemoOptions Options(const Scratch& s, const std::string& policy, int count) {
  WebDemoOptions o;
  o.outDir = (s.root / "demo").string();
  o.siteDir = s.site.string();
  o.policySpec = policy;
  o.scenarios = Dataset(count);
  return o;
}

nlohmann::json Manifest(const fs::path& demo) {
  return nlohmann::json::parse(io::ReadFile((demo / "policies" / "policies.json").string()));
}

TEST(WebDemo, HoldsTheSiteTheWeightsAndTheScenarioAndOpensOnIt) {
  Scratch s;
  WebDemoOptions o = Options(s, "cam:" + s.weights.string() + ",best=4", 3);
  o.index = 2;
  const WebDemoReport report = ExportWebDemo(o);
  const fs::path demo = o.outDir;
  for (const char* f : {"index.html", "mrta-studio.wasm", "fonts/DejaVuSans.ttf", "policies/my-policy.bin"}) {
    EXPECT_TRUE(fs::is_regular_file(demo / f)) << f;
  }
  EXPECT_EQ(io::LoadScenarios((demo / "scenario.jsonl").string()).scenarios.size(), 3u);
  const nlohmann::json m = Manifest(demo);
  EXPECT_EQ(m["policies"], nlohmann::json::array({"my-policy.bin"}));
  EXPECT_EQ(m["demo"]["scenario"], "scenario.jsonl");
  EXPECT_EQ(m["demo"]["index"], 2);
  EXPECT_EQ(m["demo"]["policy"], "cam:/assets/policies/my-policy.bin,best=4");
  EXPECT_EQ(report.pagePolicy, "cam:/assets/policies/my-policy.bin,best=4");
  uintmax_t bytes = 0;
  for (const std::string& f : report.files) bytes += fs::file_size(demo / f);
  EXPECT_EQ(report.bytes, bytes);

  // Over an earlier demo, with a classical policy and one scenario: the old weights go.
  const WebDemoReport again = ExportWebDemo(Options(s, "slack", 1));
  EXPECT_FALSE(fs::exists(demo / "policies" / "my-policy.bin"));
  EXPECT_FALSE(fs::exists(demo / "scenario.jsonl"));
  EXPECT_TRUE(fs::is_regular_file(demo / "scenario.json"));
  EXPECT_EQ(Manifest(demo)["demo"]["policy"], "slack");
  EXPECT_EQ(again.pagePolicy, "slack");
}

TEST(WebDemo, RefusesWhatItCannotExport) {
  Scratch s;
  auto message = [](const WebDemoOptions& o) {
    try {
      ExportWebDemo(o);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  WebDemoOptions noSite = Options(s, "slack", 1);
  noSite.siteDir = (s.root / "nowhere").string();
  EXPECT_NE(message(noSite).find("scripts/build.sh web"), std::string::npos);
  EXPECT_NE(message(Options(s, "cam:" + (s.root / "missing.bin").string(), 1)).find("no weight file"), std::string::npos);
  WebDemoOptions badIndex = Options(s, "slack", 2);
  badIndex.index = 2;
  EXPECT_NE(message(badIndex).find("--index 2"), std::string::npos);
  WebDemoOptions busy = Options(s, "slack", 1);
  busy.outDir = s.root.string();  // holds the site and runs/, not a demo
  EXPECT_NE(message(busy).find("holds other files"), std::string::npos);
  EXPECT_FALSE(fs::exists(s.root / "index.html"));
}

}  // namespace
}  // namespace mrta::exporter
