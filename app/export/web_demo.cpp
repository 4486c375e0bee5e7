// The demo folder: the site's page, script, wasm and font, policies/ with the one weight
// file and policies.json, and the scenario. policies.json is the page's manifest (web/
// site/mrta-page.js): {"policies": [files], "demo": {"scenario", "index", "policy"}}, so
// the page opens on the demo's mission without any other request.
#include "export/web_demo.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "mrta/io/scenario_io.h"

namespace mrta::exporter {

namespace fs = std::filesystem;

namespace {

/// The site's files a demo needs, relative to the site (and to the demo).
const char* const kSiteFiles[] = {"index.html", "mrta-page.js", "mrta-studio.js", "mrta-studio.wasm",
                                  "fonts/DejaVuSans.ttf"};

/// The policies folder as the page names it (mrta-page.js writes the files there).
constexpr const char* kPagePolicies = "/assets/policies/";

/// A network spec split: "cam:", the weight file, and ",options" (or "").
struct NetworkSpec {
  std::string kind, file, options;
};

bool SplitNetwork(const std::string& spec, NetworkSpec* out) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) return false;
  out->kind = spec.substr(0, colon + 1);
  if (out->kind != "cam:" && out->kind != "am:") return false;
  const size_t comma = spec.find(',', colon);
  out->file = spec.substr(colon + 1, comma == std::string::npos ? std::string::npos : comma - colon - 1);
  out->options = comma == std::string::npos ? "" : spec.substr(comma);
  return true;
}

/// An output folder may be new, empty, or an earlier demo (which is replaced).
void CheckOutDir(const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw std::invalid_argument("--out " + out.string() + " is not a folder");
  if (fs::is_empty(out, ec) || fs::exists(out / "mrta-studio.wasm", ec)) return;
  throw std::invalid_argument("--out " + out.string() +
                              " holds other files (a demo goes into a new or empty folder, or over an earlier demo)");
}

void Copy(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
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
  NetworkSpec network;
  const bool isNetwork = SplitNetwork(options.policySpec, &network);
  if (isNetwork && !fs::is_regular_file(network.file)) {
    throw std::invalid_argument("policy '" + options.policySpec + "': no weight file " + network.file);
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
  if (isNetwork) {
    const std::string name = fs::path(network.file).filename().string();
    Copy(network.file, out / "policies" / name);
    report.files.push_back("policies/" + name);
    policies.push_back(name);
    report.pagePolicy = network.kind + kPagePolicies + name + network.options;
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
  std::ofstream(out / "policies" / "policies.json") << manifest.dump(1) << "\n";
  report.files.push_back("policies/policies.json");
  for (const std::string& f : report.files) report.bytes += fs::file_size(out / f);
  return report;
}

}  // namespace mrta::exporter
