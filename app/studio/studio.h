// MRTA Studio: the flood map under everything, and panels over it for the mission
// (policy, playback, metrics, UAVs), the scenario editor, the policy comparison and the
// training dashboard. One Studio per window; Frame() builds one ImGui frame.
#pragma once

#include <atomic>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "document.h"
#include "file_dialog.h"
#include "map_view.h"
#include "planner.h"
#include "settings.h"
#include "training_panel.h"

namespace mrta::studio {

/// Command-line options of mrta-studio.
struct StudioOptions {
  std::string scenario;        ///< scenario file (.json or .jsonl); "" = a generated flood scenario
  int index = 0;               ///< scenario of a dataset
  std::string generate;        ///< "flood:TASKS:UAVS:SEED" (or paper/authors) instead of a file
  std::string policy;          ///< policy spec; "" = the last used, else the shipped CAM
  double timeH = -1;           ///< start at this mission time (paused); < 0 = play from 0
  std::string settingsDir;     ///< "" = ~/.config/mrta-studio
  std::string assetsDir;       ///< where policies/ live
  std::string panel;           ///< panel to bring to front: mission, editor, compare, training
  std::string resumeRun;       ///< training run directory to resume at start
  bool edit = false;           ///< start with the add-task tool
  bool compare = false;        ///< run the comparison at start
  bool ignoreMouse = false;    ///< screenshots: no hover tooltips from wherever the pointer is
};

class Studio {
 public:
  explicit Studio(StudioOptions options);
  ~Studio();

  /// Builds the UI of one frame (between ImGui::NewFrame and ImGui::Render).
  void Frame();
  /// The window should close (File > Quit).
  bool quitRequested() const { return m_quit; }
  /// A plan of the current scenario is shown, nothing is being planned or compared,
  /// and the requested panel state has been reached: ready for a screenshot.
  bool Settled() const;
  /// Markers drawn in the last frame and the view, as JSON (the screenshot's sidecar).
  std::string SidecarJson() const;
  /// Shows a message in the problem popup.
  void ShowError(const std::string& message) { m_errorPopup = message; }
  /// Saves settings (theme, recent files, policy, speed).
  void SaveSettingsNow();
  /// The training dashboard (for measurement runs).
  TrainingPanel& training() { return *m_training; }
  /// Playback control (measurement runs).
  void Play(double speed);
  const Settings& settings() const { return m_settings; }
  std::string settingsDir() const { return m_settingsDir; }

 private:
  struct PolicyEntry {
    std::string label, spec;
    bool network = false;
  };
  struct CompareRow {
    std::shared_ptr<const Plan> plan;
  };

  void ApplyTheme();
  void LoadPolicyList();
  void SelectPolicy(const std::string& spec);
  PolicyChoice CurrentChoice() const;
  /// Asks the planner for the current scenario and policy. `snapshotOnly`: only the
  /// trainer's snapshot changed (keeps a comparison row on view).
  void Replan(bool snapshotOnly = false);
  void UndoRedo(bool redo);
  std::string DefaultSaveName() const;
  void UpdatePlan();
  void OpenFile(const std::string& path, int index);
  void SaveFile(const std::string& path);
  void Edit(const sim::Scenario& edited, const std::string& what, const std::string& mergeKey = "");
  void Refuse(const std::string& message);
  void NewTerrain();
  const Plan* ShownPlan() const;

  void DrawMenu();
  void DrawMap();
  void DrawMissionPanel();
  void DrawPlaybackPanel();
  void DrawUavPanel();
  void DrawEditorPanel();
  void DrawComparePanel();
  void DrawSidePanel();
  void NoteRect();
  void DrawDialogs();
  void HandleShortcuts();
  void MapInput(const ImVec2& canvasMin, const ImVec2& canvasMax);
  void Tooltip(const ImVec2& mouse);
  void StartCompare();
  /// Moves the playback time to the next (+1) or previous (-1) decision and pauses.
  void StepDecision(const Plan& plan, int direction);
  void DeleteSelected();

  StudioOptions m_options;
  std::string m_settingsDir;
  Settings m_settings;
  std::string m_iniPath;
  Document m_doc;
  MapView m_map;
  struct TerrainJob {
    std::string key;
    Terrain terrain;
  };
  std::future<TerrainJob> m_terrainJob;
  std::string m_terrainKey, m_terrainWanted;  // shown / wanted: name|width|height
  Planner m_planner;
  std::shared_ptr<const Plan> m_plan;        // newest plan of the planner
  std::shared_ptr<const Plan> m_pinned;      // a comparison row being viewed (overrides m_plan)
  uint64_t m_requestId = 0;
  std::string m_requestPolicy;

  std::vector<PolicyEntry> m_policies;
  int m_policyIndex = 0;
  int m_decode = 0;   // 0 greedy, 1 best-of-K
  int m_bestK = 16;
  char m_weightPath[512] = "";

  // Playback.
  double m_timeH = 0.0;
  bool m_playing = true;
  float m_speed = 1.0f;

  // Selection and tools.
  enum class Tool { kSelect, kAdd, kDelete };
  Tool m_tool = Tool::kSelect;
  std::vector<uint8_t> m_selected;
  bool m_depotSelected = false;
  int m_hoverTask = -1, m_hoverUav = -1, m_highlightTask = -1, m_highlightUav = -1;
  enum class Drag { kNone, kPan, kMove, kBox };
  Drag m_drag = Drag::kNone;
  ImVec2 m_dragStart{0, 0};
  double m_dragWorldX = 0, m_dragWorldY = 0;
  float m_newDeadline = 0.5f;
  std::string m_message;   // last refusal or status, shown in the editor and status bar
  bool m_messageIsError = false;
  double m_messageAt = -100;

  // Generate.
  int m_genKind = 2, m_genTasks = 200, m_genRobots = 20, m_genCount = 10, m_genSeed = 1;

  // Comparison.
  std::thread m_compareThread;
  std::atomic<bool> m_comparing{false};
  std::atomic<bool> m_cancelCompare{false};
  std::atomic<int> m_compareDone{0};
  int m_compareTotal = 0;
  mutable std::mutex m_compareMutex;
  std::vector<CompareRow> m_compareRows;
  uint64_t m_compareRevision = 0;
  int m_compareSort = 0;
  bool m_compareBestOf = true;

  std::unique_ptr<TrainingPanel> m_training;
  uint64_t m_watchedVersion = 0;
  double m_watchedAt = -100;

  FileDialog m_dialog;
  enum class DialogPurpose { kNone, kOpen, kSaveAs, kWeights, kResumeRun };
  DialogPurpose m_dialogPurpose = DialogPurpose::kNone;
  std::string m_errorPopup;
  bool m_showHelp = false;
  bool m_quit = false;
  bool m_fitRequested = true;
  uint64_t m_structureRevision = 0;  // plans older than this describe another scenario
  int m_datasetPick = 0;
  bool m_datasetSliding = false;
  bool m_showTours = true, m_showPlanned = true;
  int m_frames = 0;
  std::string m_focusPanel;
  std::vector<DrawnMarker> m_markers;
  ImVec2 m_canvasMin{0, 0}, m_canvasMax{0, 0};
  bool m_show[4] = {true, true, true, true};  // mission, playback, details (uavs/compare/training), editor
  float m_leftEdge = 0, m_rightEdge = 0, m_bottomEdge = 0;  // the map's free region this frame
};

}  // namespace mrta::studio
