// MRTA Studio: the flood map under everything, and windows over it for the mission
// (policy, playback, metrics, UAVs), the scenario editor, the policy comparison and the
// training dashboard. The Studio owns the shared model and the panels, and builds one
// ImGui frame at a time; it is the only place that knows every panel. UI thread only.
#pragma once

#include <string>

#include "panels/compare.h"
#include "panels/dialogs.h"
#include "panels/editor.h"
#include "panels/map.h"
#include "panels/menu.h"
#include "panels/mission.h"
#include "panels/playback.h"
#include "panels/training.h"
#include "panels/uav_table.h"
#include "studio_model.h"

namespace mrta::studio {

class Studio {
 public:
  /// Needs a current ImGui context (it keeps its window layout in the settings directory).
  explicit Studio(StudioOptions options);
  /// Saves the settings and the window layout.
  ~Studio();

  /// Builds the UI of one frame (between ImGui::NewFrame and ImGui::Render).
  void Frame();
  /// ImGui::NewFrame, Frame() and ImGui::Render: what every platform's main loop calls
  /// between reading input and rendering. An exception becomes a message, not the end.
  void BuildFrame();
  /// The window should close (File > Quit).
  bool quitRequested() const { return m_model.quit; }
  /// A plan of the current scenario is shown, nothing is being planned or compared,
  /// and the requested panel state has been reached: ready for a screenshot.
  bool Settled() const;
  /// Shows a message in the problem popup.
  void ShowError(const std::string& message) { m_model.errorPopup = message; }
  /// Starts playing at `speed` (measurement runs).
  void Play(double speed);
  /// Opens a file the user chose (a dialog) or dropped (the web page) for `purpose`.
  void UseChosenFile(const ChosenFile& chosen);
  /// Chooses the policy `spec` (PolicyList::Select) and re-plans (the web page's API).
  void SelectPolicy(const std::string& spec);
  /// Opens a share link (StudioModel::OpenShareLink); false for a bad one (its message in
  /// the problem popup).
  bool OpenShareLink(const std::string& link) { return m_model.OpenShareLink(link); }

  /// The policy comparison is running.
  bool Comparing() const { return m_compare.Busy(); }
  const StudioModel& model() const { return m_model; }
  const MapPanel& map() const { return m_map; }
  /// The training dashboard (measurement runs).
  TrainingPanel& training() { return m_training; }
  const TrainingPanel& training() const { return m_training; }

 private:
  void DrawDetails();

  StudioModel m_model;
  std::string m_iniPath;  // ImGui keeps a pointer to it while the studio lives
  MenuBar m_menu;
  MissionPanel m_mission;
  PlaybackPanel m_playback;
  EditorPanel m_editor;
  UavTablePanel m_uavs;
  ComparePanel m_compare;
  TrainingPanel m_training;
  MapPanel m_map;
  DialogsPanel m_dialogs;
};

}  // namespace mrta::studio
