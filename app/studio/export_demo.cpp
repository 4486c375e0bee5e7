// The desktop's File > Export web demo...: app/export/web_demo.h over the model's
// dataset and policy, with the site this build knows (mrta export-web's default).
#include "export_demo.h"

#include <cstdio>
#include <exception>

#include "export/web_demo.h"

namespace mrta::studio {

bool CanExportWebDemo() { return true; }

void ExportWebDemo(StudioModel& model, const std::string& dir) {
  if (model.training.watching && model.training.snapshot) {
    model.errorPopup = "Export web demo: a training snapshot is not a file; save the run's policy and choose it first";
    return;
  }
  exporter::WebDemoOptions demo;
  demo.outDir = dir;
  demo.siteDir = exporter::DefaultSiteDir();
  demo.policySpec = model.policies.Current().spec;
  demo.scenarios = model.doc.dataset();
  demo.index = model.doc.index();
  demo.scenarios[demo.index] = model.doc.scenario();  // with the edits not saved yet
  try {
    const exporter::WebDemoReport report = exporter::ExportWebDemo(demo);
    char size[32];
    std::snprintf(size, sizeof size, "%.2f MB", report.bytes / 1e6);
    model.Note("Exported a web demo to " + dir + " (" + std::to_string(report.files.size()) + " files, " + size +
               "): serve the folder from any static host");
  } catch (const std::exception& e) {
    model.errorPopup = std::string("Export web demo: ") + e.what();
  }
}

}  // namespace mrta::studio
