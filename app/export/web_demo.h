// A static web demo: the web studio's site (build-web/site/) copied into a folder with one
// scenario (or dataset) and one policy, opening on that mission from any static host.
// Used by `mrta export-web` and the desktop studio's File > Export web demo.... Native
// only (it reads the built site from the file system).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mrta/sim/scenario.h"

namespace mrta::exporter {

/// What to export.
struct WebDemoOptions {
  std::string outDir;   ///< the folder to write (created; an earlier demo there is replaced)
  std::string siteDir;  ///< the built site: index.html, mrta-page.js, mrta-studio.js/.wasm, fonts/
  /// The policy the demo flies: a classical name ("slack") or "cam:FILE[,options]" /
  /// "am:FILE[,options]"; FILE (any weight file, one the user trained too) is copied in.
  std::string policySpec;
  std::vector<sim::Scenario> scenarios;  ///< the scenario, or a dataset (.jsonl in the demo)
  int index = 0;                          ///< the scenario the demo opens on
};

/// What was written.
struct WebDemoReport {
  std::vector<std::string> files;  ///< relative to outDir
  uintmax_t bytes = 0;             ///< their total size
  std::string pagePolicy;          ///< the spec the page flies ("cam:/assets/policies/NAME.bin,...")
};

/// The site folder this build knows (the build's MRTA_WEB_SITE_DIR, else build-web/site
/// under the source tree).
std::string DefaultSiteDir();

/// Writes the demo. Throws std::invalid_argument / std::runtime_error with a one-line
/// message: no site (build it with scripts/build.sh web), a missing weight file, a bad
/// index, an output folder that holds something other than an earlier demo.
WebDemoReport ExportWebDemo(const WebDemoOptions& options);

}  // namespace mrta::exporter
