#include "panels/dialogs.h"

#include <imgui.h>

namespace mrta::studio {

namespace {

void OpenFor(FileDialog* dialog, FilePurpose purpose, const StudioModel& model) {
  switch (purpose) {
    case FilePurpose::kOpen:
      dialog->Open(FileDialog::Mode::kOpen, "Open scenario", model.doc.path(), {".json", ".jsonl", ".ndjson"});
      break;
    case FilePurpose::kSaveAs:
      dialog->Open(FileDialog::Mode::kSave, "Save scenario", model.DefaultSaveName(), {".json", ".jsonl"});
      break;
    case FilePurpose::kWeights:
      dialog->Open(FileDialog::Mode::kOpen, "Open weight file", model.assetsDir + "/policies/", {".bin"});
      break;
    case FilePurpose::kResumeRun:
      dialog->Open(FileDialog::Mode::kOpen, "Resume a training run (pick its checkpoint.bin)", "runs/", {".bin"});
      break;
    case FilePurpose::kMetrics:
      dialog->Open(FileDialog::Mode::kOpen, "Open a training run's metrics", "runs/", {".jsonl"});
      break;
    case FilePurpose::kExportWeb:
      dialog->Open(FileDialog::Mode::kSave, "Export web demo (a new folder)", "mrta-demo", {});
      break;
  }
}

}  // namespace

std::optional<ChosenFile> DialogsPanel::DrawFileDialog(StudioModel& model) {
  if (model.fileRequest) {
    m_purpose = *model.fileRequest;
    OpenFor(&m_fileDialog, m_purpose, model);
    model.fileRequest.reset();
  }
  std::optional<ChosenFile> chosen;
  if (m_fileDialog.Draw()) chosen = ChosenFile{m_purpose, m_fileDialog.path()};
  model.fileDialogOpen = m_fileDialog.IsOpen();
  return chosen;
}

void DialogsPanel::DrawPopups(StudioModel& model) {
  if (!model.errorPopup.empty()) ImGui::OpenPopup("Problem");
  if (ImGui::BeginPopupModal("Problem", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::PushTextWrapPos(560);
    ImGui::TextUnformatted(model.errorPopup.c_str());
    ImGui::PopTextWrapPos();
    if (ImGui::Button("OK", ImVec2(120, 0))) {
      model.errorPopup.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }
  if (!model.showHelp) return;
  ImGui::SetNextWindowSize(ImVec2(460, 0), ImGuiCond_Appearing);
  if (ImGui::Begin("Keyboard and mouse", &model.showHelp)) {
    ImGui::TextUnformatted(
        "Map: wheel zooms about the cursor, drag (left on empty ground, right or\n"
        "middle anywhere) pans, F fits the area, T shows or hides the tours, P the\n"
        "planned legs.\n"
        "Space play / pause, Left / Right one decision back / forward, Home to t = 0.\n"
        "Tools: V select and move (click, shift-click adds, ctrl-click toggles,\n"
        "shift- or ctrl-drag selects a box, drag moves), A add a task by clicking,\n"
        "D delete by clicking; Del deletes the selection.\n"
        "Ctrl+Z undo, Ctrl+Y or Ctrl+Shift+Z redo, Ctrl+S save, Ctrl+O open.");
  }
  ImGui::End();
}

}  // namespace mrta::studio
