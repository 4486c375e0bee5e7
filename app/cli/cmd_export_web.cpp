// mrta export-web: a static web demo folder (the web studio, one policy, one scenario or
// dataset) that opens on that mission from any static host (app/export/web_demo.h).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/common.h"
#include "export/web_demo.h"
#include "mrta/io/scenario_io.h"

namespace mrta::cli {

namespace {

struct ExportWebOptions {
  std::string out, policy, data, site = exporter::DefaultSiteDir();
  int index = 0;
};

void ExportWeb(const ExportWebOptions& opt) {
  MakePolicy(opt.policy);  // the spec must fly here (its weight file exists and is of its kind)
  exporter::WebDemoOptions demo;
  demo.outDir = opt.out;
  demo.siteDir = opt.site;
  demo.policySpec = opt.policy;
  demo.scenarios = io::LoadScenarios(opt.data).scenarios;
  demo.index = opt.index;
  const exporter::WebDemoReport report = exporter::ExportWebDemo(demo);
  std::printf("%s: %zu files, %.2f MB; the page flies %s on scenario %d (%s)\n", opt.out.c_str(), report.files.size(),
              report.bytes / 1e6, report.pagePolicy.c_str(), opt.index, demo.scenarios[opt.index].name.c_str());
  std::printf("serve it from any static host, e.g. python3 -m http.server -d %s\n", opt.out.c_str());
}

}  // namespace

void RegisterExportWeb(CLI::App& app) {
  auto opt = std::make_shared<ExportWebOptions>();
  CLI::App* cmd = app.add_subcommand("export-web", "Write a static web demo folder that opens on a mission (docs/web.md)");
  cmd->add_option("--out,-o", opt->out, "the folder to write")->required();
  cmd->add_option("--policy,-p", opt->policy, "policy: classical (slack, edf, ...) or cam:FILE / am:FILE[,best=K,...]")
      ->required();
  cmd->add_option("--data,-d", opt->data, "scenario file (.json or .jsonl)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--index,-i", opt->index, "the scenario the demo opens on (0-based)")->capture_default_str();
  cmd->add_option("--site", opt->site, "the built web studio (scripts/build.sh web)")->capture_default_str();
  cmd->callback([opt]() { ExportWeb(*opt); });
}

}  // namespace mrta::cli
