#include "panels/menu.h"

#include <algorithm>
#include <cstdio>

#include <imgui.h>

#include "export_demo.h"
#include "file_dialog.h"
#include "panels/widgets.h"
#include "platform/keys.h"

namespace mrta::studio {

namespace {

void SelectAll(StudioModel& model) {
  std::fill(model.selection.tasks.begin(), model.selection.tasks.end(), 1);
}

void DrawFileMenu(StudioModel& model) {
  if (ImGui::MenuItem("Open scenario...", "Ctrl+O")) model.RequestFile(FilePurpose::kOpen);
  if (ImGui::BeginMenu("Open recent", !model.settings.recent.empty())) {
    std::string chosen;
    for (const std::string& r : model.settings.recent) {
      if (ImGui::MenuItem(r.c_str())) chosen = r;
    }
    ImGui::EndMenu();
    if (!chosen.empty()) model.OpenFile(chosen, 0);
  }
  if (ImGui::MenuItem("Save", "Ctrl+S", false, !model.doc.path().empty())) model.SaveFile(model.doc.path());
  if (ImGui::MenuItem("Save as...", "Ctrl+Shift+S")) model.RequestFile(FilePurpose::kSaveAs);
  if (ImGui::MenuItem("Copy share link")) {
    // The scenario, policy, time and view as a link (docs/share-links.md), on the clipboard.
    std::string summary;
    const std::string link = model.ShareLink(&summary);
    if (link.empty()) {
      model.Refuse(summary);
    } else {
      OfferShareLink(link);
      model.Note(summary);
    }
  }
  if (CanExportWebDemo() && ImGui::MenuItem("Export web demo...")) model.RequestFile(FilePurpose::kExportWeb);
  ImGui::Separator();
  if (ImGui::MenuItem("Quit", "Alt+F4")) model.quit = true;
}

void DrawEditMenu(StudioModel& model) {
  const Document& doc = model.doc;
  if (ImGui::MenuItem(("Undo " + doc.UndoLabel()).c_str(), "Ctrl+Z", false, doc.CanUndo())) model.UndoRedo(History::kUndo);
  if (ImGui::MenuItem(("Redo " + doc.RedoLabel()).c_str(), "Ctrl+Y", false, doc.CanRedo())) model.UndoRedo(History::kRedo);
  ImGui::Separator();
  if (ImGui::MenuItem("Select all tasks", "Ctrl+A")) SelectAll(model);
  if (ImGui::MenuItem("Select tool", "V", model.tool == Tool::kSelect)) model.tool = Tool::kSelect;
  if (ImGui::MenuItem("Add-task tool", "A", model.tool == Tool::kAdd)) model.tool = Tool::kAdd;
  if (ImGui::MenuItem("Delete tool", "D", model.tool == Tool::kDelete)) model.tool = Tool::kDelete;
  if (ImGui::MenuItem("What-if tool (reported now, lost now)", "R", model.tool == Tool::kWhatIf)) {
    model.tool = Tool::kWhatIf;
  }
}

void DrawViewMenu(StudioModel& model) {
  MapRequests& map = model.mapRequests;
  if (ImGui::MenuItem("Fit to area", "F")) map.fit = true;
  ImGui::MenuItem("Show tours", "T", &map.showTours);
  ImGui::MenuItem("Show planned legs", "P", &map.showPlanned);
  ImGui::MenuItem("Show victims not yet reported (faded)", "U", &map.showUnreported);
  ImGui::Separator();
  static const struct {
    const char* name;
    Window window;
  } kWindows[] = {{"Mission", Window::kMission},
                  {"Playback", Window::kPlayback},
                  {"Details (UAVs, compare, training)", Window::kDetails},
                  {"Editor", Window::kEditor}};
  for (const auto& w : kWindows) ImGui::MenuItem(w.name, nullptr, &model.windows[w.window]);
  ImGui::Separator();
  if (ImGui::BeginMenu("Theme")) {
    for (const char* t : {"dark", "light", "classic"}) {
      if (ImGui::MenuItem(t, nullptr, model.settings.theme == t)) {
        model.settings.theme = t;
        ApplyTheme(t);
      }
    }
    ImGui::EndMenu();
  }
}

}  // namespace

void MenuBar::HandleShortcuts(StudioModel& model) {
  const ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput || model.FileDialogActive() || ImGui::IsPopupOpen("", ImGuiPopupFlags_AnyPopupId)) return;
  if (io.KeyCtrl) {
    if (KeyPressed(Key::kZ)) {
      model.UndoRedo(io.KeyShift ? History::kRedo : History::kUndo);
    } else if (KeyPressed(Key::kY)) {
      model.UndoRedo(History::kRedo);
    } else if (KeyPressed(Key::kS)) {
      if (model.doc.path().empty() || io.KeyShift) model.RequestFile(FilePurpose::kSaveAs);
      else model.SaveFile(model.doc.path());
    } else if (KeyPressed(Key::kO)) {
      model.RequestFile(FilePurpose::kOpen);
    } else if (KeyPressed(Key::kA)) {
      SelectAll(model);
    }
    return;
  }
  Playback& pb = model.playback;
  if (KeyPressed(Key::kSpace)) {
    if (const Plan* p = model.ShownPlan(); p && pb.timeH >= p->timeline->EndH()) pb.timeH = 0;
    pb.playing = !pb.playing;
  }
  const Plan* plan = model.ShownPlan();
  if (plan && KeyPressed(Key::kRight, Repeat::kYes)) pb.Step(*plan, Playback::Direction::kForward);
  if (plan && KeyPressed(Key::kLeft, Repeat::kYes)) pb.Step(*plan, Playback::Direction::kBack);
  if (KeyPressed(Key::kHome)) pb.timeH = 0;
  if (KeyPressed(Key::kF)) model.mapRequests.fit = true;
  if (KeyPressed(Key::kT)) model.mapRequests.showTours = !model.mapRequests.showTours;
  if (KeyPressed(Key::kP)) model.mapRequests.showPlanned = !model.mapRequests.showPlanned;
  if (KeyPressed(Key::kU)) model.mapRequests.showUnreported = !model.mapRequests.showUnreported;
  if (KeyPressed(Key::kV) || KeyPressed(Key::kEscape)) model.tool = Tool::kSelect;
  if (KeyPressed(Key::kA)) model.tool = Tool::kAdd;
  if (KeyPressed(Key::kD)) model.tool = Tool::kDelete;
  if (KeyPressed(Key::kR)) model.tool = Tool::kWhatIf;
  if (KeyPressed(Key::kDelete) || KeyPressed(Key::kBackspace)) model.DeleteSelected();
}

void MenuBar::Draw(StudioModel& model) {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    DrawFileMenu(model);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    DrawEditMenu(model);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    DrawViewMenu(model);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    if (ImGui::MenuItem("Keyboard and mouse")) model.showHelp = true;
    ImGui::EndMenu();
  }
  // Status on the right of the menu bar.
  char status[256];
  const Plan* plan = model.ShownPlan();
  const std::string& name = model.doc.scenario().name;
  std::snprintf(status, sizeof status, "%s | %s%s | %.1f ms/frame", name.empty() ? "(unnamed)" : name.c_str(),
                plan ? plan->policy.c_str() : "no plan", model.planner.Busy() ? " (planning...)" : "",
                1000.0f / std::max(1.0f, ImGui::GetIO().Framerate));
  ImGui::SameLine(ImGui::GetWindowWidth() - ImGui::CalcTextSize(status).x - 16);
  ImGui::TextDisabled("%s", status);
  ImGui::EndMainMenuBar();
}

}  // namespace mrta::studio
