#include "studio.h"

#include <algorithm>
#include <filesystem>

#include <imgui.h>
#include <imgui_internal.h>  // ErrorCheckEndFrameRecover

#include "export_demo.h"
#include "panels/widgets.h"

namespace mrta::studio {

Studio::Studio(StudioOptions options) : m_model(options) {
  m_iniPath = m_model.settingsDir + "/imgui.ini";
  ImGui::GetIO().IniFilename = m_iniPath.c_str();
  ApplyTheme(m_model.settings.theme);
  if (!options.resumeRun.empty()) {
    m_training.SetRunDir(options.resumeRun);
    const std::string problem = m_training.ResumeDir(options.resumeRun);
    if (!problem.empty()) m_model.errorPopup = problem;
    if (!options.edit && options.panel.empty()) m_model.focus = Focus::kTraining;
  }
  if (!options.followRun.empty()) {
    m_training.SetRunDir(options.followRun);
    const std::string problem = m_training.FollowDir(options.followRun);
    if (!problem.empty()) m_model.errorPopup = problem;
    if (!options.edit && options.panel.empty()) m_model.focus = Focus::kTraining;
  }
  m_model.Replan();
  if (options.compare) m_compare.Start(m_model);
}

Studio::~Studio() {
  m_compare.Cancel();
  m_model.SaveSettingsNow();
  // ImGui keeps a pointer to m_iniPath: save the layout now and let go of it.
  ImGui::SaveIniSettingsToDisk(m_iniPath.c_str());
  ImGui::GetIO().IniFilename = nullptr;
}

void Studio::Play(double speed) {
  m_model.playback.speed = static_cast<float>(speed);
  m_model.playback.playing = true;
}

bool Studio::Settled() const {
  const StudioModel& m = m_model;
  if (m.frames < 3 || m.planner.Busy() || m_compare.Busy() || !m_map.TerrainReady()) return false;
  return m.plan && m.plan->request == m.requestId;
}

void Studio::BuildFrame() {
  ImGui::NewFrame();
  try {
    Frame();
  } catch (const std::exception& e) {
    // Nothing a frame does should throw; if it does, say so and keep the session.
    ShowError(std::string("unexpected error: ") + e.what());
    ImGui::ErrorCheckEndFrameRecover(nullptr);
  }
  ImGui::Render();
}

void Studio::Frame() {
  // What the workers finished since the last frame.
  m_training.Poll();
  m_model.training.watching = m_training.watching();
  m_model.training.snapshot = m_training.Snapshot(&m_model.training.version);
  m_model.BeginFrame(ImGui::GetTime());
  m_map.UpdateTerrain(m_model);

  // Playback clock.
  const ImGuiIO& io = ImGui::GetIO();
  Playback& pb = m_model.playback;
  if (const Plan* plan = m_model.ShownPlan()) {
    pb.Advance(io.DeltaTime, plan->timeline->EndH());
    pb.timeH = std::clamp(pb.timeH, 0.0, plan->timeline->EndH());
  }

  // The windows note the part of the map they leave free; the map draws behind them.
  m_menu.HandleShortcuts(m_model);
  m_menu.Draw(m_model);
  m_model.freeRegion = {0, io.DisplaySize.x, io.DisplaySize.y};
  if (m_model.windows[Window::kMission]) m_mission.Draw(m_model);
  if (m_model.windows[Window::kPlayback]) m_playback.Draw(m_model);
  if (m_model.windows[Window::kEditor]) m_editor.Draw(m_model);
  if (m_model.windows[Window::kDetails]) DrawDetails();
  m_map.Draw(m_model);

  if (std::optional<FilePurpose> request = m_training.TakeFileRequest()) m_model.RequestFile(*request);
  if (std::optional<ChosenFile> chosen = m_dialogs.DrawFileDialog(m_model)) UseChosenFile(*chosen);
  m_dialogs.DrawPopups(m_model);
  if (m_model.frames == 2) m_model.focus = Focus::kNone;
}

void Studio::DrawDetails() {
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - 470, 30), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(460, io.DisplaySize.y - 40), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Details", &m_model.windows[Window::kDetails])) {
    ImGui::End();
    return;
  }
  NoteWindowRect(&m_model.freeRegion);
  if (ImGui::BeginTabBar("tabs")) {
    // The tab --panel asks for is selected in the first frames.
    auto flags = [&](Focus tab) {
      return m_model.frames <= 2 && m_model.focus == tab ? ImGuiTabItemFlags_SetSelected : 0;
    };
    if (ImGui::BeginTabItem("UAVs", nullptr, 0)) {
      m_uavs.Draw(m_model);
      ImGui::EndTabItem();
    }
    if (ImGui::BeginTabItem("Compare policies", nullptr, flags(Focus::kCompare))) {
      m_compare.Draw(m_model);
      ImGui::EndTabItem();
    }
    if (ImGui::BeginTabItem("Training", nullptr, flags(Focus::kTraining))) {
      m_training.Draw();
      ImGui::EndTabItem();
    }
    ImGui::EndTabBar();
  }
  ImGui::End();
}

void Studio::SelectPolicy(const std::string& spec) {
  m_model.policies.Select(spec);
  m_model.Replan();
}

void Studio::UseChosenFile(const ChosenFile& chosen) {
  switch (chosen.purpose) {
    case FilePurpose::kOpen: m_model.OpenFile(chosen.path, 0); break;
    case FilePurpose::kSaveAs: m_model.SaveFile(chosen.path); break;
    case FilePurpose::kWeights:
      try {
        m_model.policies.Select(NetworkSpecFor(chosen.path));
      } catch (const std::exception& e) {
        m_model.Refuse(e.what());  // e.g. a file name with a comma, which a spec cannot hold
        break;
      }
      m_model.Replan();
      break;
    case FilePurpose::kResumeRun: {
      const std::string dir = std::filesystem::path(chosen.path).parent_path().string();
      m_training.SetRunDir(dir);
      m_training.ResumeDir(dir);
      break;
    }
    case FilePurpose::kMetrics: m_training.OpenMetrics(chosen.path); break;
    case FilePurpose::kExportWeb: ExportWebDemo(m_model, chosen.path); break;
  }
}

}  // namespace mrta::studio
