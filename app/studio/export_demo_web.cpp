// The page's File > Export web demo...: not offered (the page is a demo already; `mrta
// export-web` and the desktop studio write one).
#include "export_demo.h"

namespace mrta::studio {

bool CanExportWebDemo() { return false; }

void ExportWebDemo(StudioModel& model, const std::string& /*dir*/) {
  model.errorPopup = "Export web demo is in the desktop studio and `mrta export-web`";
}

}  // namespace mrta::studio
