// mrta report: regenerates, from the shipped policies and the authors' test sets, a
// Markdown report with gnuplot figures: learning curves (the paper's Fig. 4), box plots
// at 200 tasks (Fig. 5), cost and completion against the task count (Fig. 6), harder
// settings, live missions (dynamic flood sets against their clairvoyant versions) and
// decision times; and the policies' MANIFEST.json. The parts are in report/:
// evaluate (the policies and the test sets), figures (gnuplot data and script), markdown
// (README.md), manifest (MANIFEST.json).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>

#include "cli/commands.h"
#include "cli_options.h"
#include "cli/report/evaluate.h"
#include "cli/report/manifest.h"
#include "cli/report/markdown.h"
#include "cli/report/options.h"
#include "cli/report/text.h"
#include "shipped_policies.h"

namespace mrta::cli {

void RegisterReport(CLI::App& app) {
  using report::ReportOptions;
  auto opt = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand("report", "Regenerate the results report (Markdown + gnuplot figures)");
  cmd->add_option("--out,-o", opt->out, "report folder to write (README.md, figures, data, report.gp)")
      ->required()
      ->check(mrta::app::NonEmptyPath());
  std::string files;
  for (const app::ShippedPolicy& shipped : app::kShippedPolicies) files += std::string(shipped.role) + ".bin, ";
  cmd->add_option("--policies", opt->policies, "folder with " + files + "and their .metrics.jsonl")
      ->capture_default_str();
  cmd->add_option("--scenarios,-n", opt->scenarios, "scenarios per setting (100 = the authors' whole test sets)")
      ->check(mrta::app::Within(1, 100000))
      ->capture_default_str();
  cmd->add_option("--best,-k", opt->best, "K of best-of-K sampling")->check(mrta::app::Within(1, 100000))->capture_default_str();
  cmd->add_option("--temperatures", opt->temperatures, "sampling temperatures of best-of-K (a row each)")
      ->delimiter(',')
      ->check(mrta::app::Within(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--budgets", opt->budgets, "section 6: the search's CPU budgets per mission, seconds, ascending")
      ->delimiter(',')
      ->check(mrta::app::Within(1e-4, 3600.0))
      ->capture_default_str();
  cmd->add_option("--best-ks", opt->bestKs, "section 6: the K of the best-of-K curve")
      ->delimiter(',')
      ->check(mrta::app::Within(1, 100000))
      ->capture_default_str();
  cmd->add_option("--search-scenarios", opt->searchScenarios, "section 6: scenarios of the budget curves")
      ->check(mrta::app::Within(1, 100000))
      ->capture_default_str();
  cmd->add_option("--threads,-j", opt->threads, "worker threads (0 = all cores; timing is single-thread)")
      ->check(mrta::app::Within(0, 1024))
      ->capture_default_str();
  auto noManifest = std::make_shared<bool>(false);
  cmd->add_option("--manifest", opt->manifest,
                  std::string("the manifest to regenerate (default: POLICIES/") + report::kManifestName +
                      ", only with the authors' whole test sets, --scenarios 100)");
  cmd->add_flag("--no-manifest", *noManifest, "do not regenerate the manifest");
  cmd->callback([opt, noManifest]() {
    const auto start = std::chrono::steady_clock::now();
    // Fail before any long evaluation when the figures cannot be drawn.
    const std::string gnuplot = report::FindOnPath("gnuplot");
    if (gnuplot.empty()) {
      throw std::runtime_error("mrta report needs gnuplot, which is not on PATH (Debian package gnuplot-nox)");
    }
    // The manifest records the authors' whole sets: a smaller report leaves it alone.
    if (*noManifest) {
      opt->manifest.clear();
    } else if (opt->manifest.empty() && opt->scenarios == report::kAuthorsScenarios) {
      opt->manifest = opt->policies + "/" + report::kManifestName;
    } else if (opt->manifest.empty()) {
      std::fprintf(stderr, "mrta report: %s/%s left as it is (--scenarios %d is not the authors' whole sets)\n",
                   opt->policies.c_str(), report::kManifestName, opt->scenarios);
    }
    report::ReportWriter writer(*opt, report::FindNetworks(opt->policies));
    std::optional<report::Manifest> manifest;
    if (!opt->manifest.empty()) manifest = report::Manifest::Prepare(opt->manifest, *opt, writer.networks());
    std::filesystem::create_directories(opt->out);
    writer.Header();
    writer.Learning();
    writer.Headline();
    writer.Scaling();
    writer.Harder();
    writer.Live();
    writer.DecisionTime();
    writer.Search();
    const size_t figures = writer.Finish(gnuplot);
    if (manifest) {
      manifest->Write(writer.evaluator(), writer.greedy());
      std::fprintf(stderr, "mrta report: wrote %s\n", manifest->path().c_str());
    }
    std::fprintf(stderr, "mrta report: wrote %s/README.md and %zu figures in %.0f s\n", opt->out.c_str(), figures,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  });
}

}  // namespace mrta::cli
