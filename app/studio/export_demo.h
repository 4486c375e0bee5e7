// File > Export web demo...: the current scenario (its dataset) and policy as a static
// web demo folder (app/export/web_demo.h). One implementation per build, chosen in CMake:
// export_demo.cpp on the desktop, export_demo_web.cpp in the page (which is a demo
// already, and has no built site to copy).
#pragma once

#include <string>

#include "studio_model.h"

namespace mrta::studio {

/// Whether this build offers File > Export web demo....
bool CanExportWebDemo();

/// Writes a web demo of `model`'s dataset, opening on its scenario with its policy, into
/// the folder `dir`; what was written goes to the status, a problem to the popup.
void ExportWebDemo(StudioModel& model, const std::string& dir);

}  // namespace mrta::studio
