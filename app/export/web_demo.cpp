// The demo folder: the site's page, script, wasm and font, policies/ with the one weight
// file and policies.json, and the scenario. policies.json is the page's manifest (web/
// site/mrta-page.js): {"policies": [files], "demo": {"scenario", "index", "policy"}}, so
// the page opens on the demo's mission without any other request.
#include "export/web_demo.h"

#include <filesystem>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "mrta/infer/policy.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/files.h"

namespace mrta::exporter {

namespace fs = std::filesystem;

namespace {

/// The site's files a demo needs, relative to the site (and to the demo).
const char* const kSiteFiles[] = {"index.html", "mrta-page.js", "mrta-studio.js", "mrta-studio.wasm",
                                  "fonts/DejaVuSans.ttf"};

/// The policies folder as the page names it (mrta-page.js writes the files there).
constexpr const char* kPagePolicies = "/assets/policies/";

/// An output folder may be new, empty, or an earlier demo (which is replaced).
void CheckOutDir(const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw std::invalid_argument("--out " + out.string() + " is not a folder");
  if (fs::is_empty(out, ec) || fs::exists(out / "mrta-studio.wasm", ec)) return;
  throw std::invalid_argument("--out " + out.string() +
                              " holds other files (a demo goes into a new or empty folder, or over an earlier demo)");
}

/// Copies a file through the project's one writer (atomic; a symlink's target written).
void Copy(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  sim::WriteFileAtomic(to.string(), sim::ReadWholeFile(from.string(), {sim::kMaxWeightFileBytes, sim::Pipes::kRefuse, "file"}));
}

}  // namespace

std::string DefaultSiteDir() { return MRTA_DEFAULT_SITE_DIR; }

WebDemoReport ExportWebDemo(const WebDemoOptions& options) {
  const fs::path site(options.siteDir), out(options.outDir);
  for (const char* f : kSiteFiles) {
    if (!fs::is_regular_file(site / f)) {
      throw std::runtime_error("no web studio in " + site.string() + " (" + f +
                               " is missing): build it with `bash scripts/build.sh web`");
    }
  }
  if (options.scenarios.empty()) throw std::invalid_argument("nothing to export: no scenario");
  if (options.index < 0 || options.index >= static_cast<int>(options.scenarios.size())) {
    throw std::invalid_argument("--index " + std::to_string(options.index) + ": the data holds " +
                                std::to_string(options.scenarios.size()) + " scenarios");
  }
  WebDemoReport report;
  std::optional<infer::NetworkSpec> network = infer::ParseNetworkSpec(options.policySpec);  // the one parser
  if (network && !fs::is_regular_file(network->path)) {
    throw std::invalid_argument("policy '" + options.policySpec + "': no weight file " + network->path);
  }
  CheckOutDir(out);
  // An earlier demo's policies and scenario go; the rest is overwritten.
  std::error_code ec;
  fs::remove_all(out / "policies", ec);
  fs::remove(out / "scenario.json", ec);
  fs::remove(out / "scenario.jsonl", ec);
  fs::create_directories(out);

  for (const char* f : kSiteFiles) {
    Copy(site / f, out / f);
    report.files.push_back(f);
  }
  nlohmann::json policies = nlohmann::json::array();
  if (network) {
    const std::string name = fs::path(network->path).filename().string();
    Copy(network->path, out / "policies" / name);
    report.files.push_back("policies/" + name);
    policies.push_back(name);
    network->path = kPagePolicies + name;
    report.pagePolicy = network->ToText();
  } else {
    report.pagePolicy = options.policySpec;
  }
  const std::string scenarioFile = options.scenarios.size() > 1 ? "scenario.jsonl" : "scenario.json";
  io::SaveScenarios((out / scenarioFile).string(), options.scenarios);
  report.files.push_back(scenarioFile);
  const nlohmann::json manifest = {
      {"policies", policies},
      {"demo", {{"scenario", scenarioFile}, {"index", options.index}, {"policy", report.pagePolicy}}}};
  fs::create_directories(out / "policies");
  sim::WriteFileAtomic((out / "policies" / "policies.json").string(),
                       manifest.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  report.files.push_back("policies/policies.json");
  for (const std::string& f : report.files) report.bytes += fs::file_size(out / f);
  return report;
}

}  // namespace mrta::exporter
