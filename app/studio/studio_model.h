// The studio's shared model: what every panel reads and changes, and the commands they
// share (edit, open, save, undo, re-plan). Panels talk to it, never to each other. No
// ImGui or GL here; the UI thread owns it and passes the frame's clock in BeginFrame.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "document.h"
#include "improver.h"
#include "mrta/infer/network.h"
#include "planner.h"
#include "settings.h"
#include "share/share_link.h"

namespace mrta::studio {

/// Command-line options of mrta-studio.
struct StudioOptions {
  std::string scenario;        ///< scenario file (.json or .jsonl); "" = a generated flood scenario
  int index = 0;               ///< scenario of a dataset
  std::string generate;        ///< "flood:TASKS:UAVS:SEED" (or paper/authors) instead of a file
  std::string open;            ///< a share link (docs/share-links.md) instead of a file
  std::string shareBase = "index.html";  ///< the page "Copy share link" links to (its address without '#')
  std::string policy;          ///< policy spec; "" = the last used, else the shipped CAM
  double timeH = -1;           ///< start at this mission time (paused); < 0 = play from 0
  std::string settingsDir;     ///< "" = ~/.config/mrta-studio
  std::string assetsDir;       ///< where policies/ live
  std::string panel;           ///< panel to bring to front: mission, editor, compare, training
  std::string resumeRun;       ///< training run directory to resume at start
  std::string followRun;       ///< training run directory (another process's) to follow at start
  bool edit = false;           ///< start with the add-task tool
  bool improve = false;        ///< start Improve plan once the first plan is there
  bool compare = false;        ///< run the comparison at start
  bool ignoreMouse = false;    ///< screenshots: no hover tooltips from wherever the pointer is
  bool recordMarkers = false;  ///< the map notes every marker it draws (implied by ignoreMouse)
};

/// How a network policy decodes.
enum class Decode { kGreedy, kBestOf };

/// What a default policy is for: a static scenario, or a live one (victims reported
/// during the mission or UAVs lost: sim::Scenario::Dynamic).
enum class MissionKind { kStatic, kLive };
MissionKind KindOf(const sim::Scenario& scenario);

/// The policies to choose from and the one chosen for the map's mission.
struct PolicyList {
  struct Entry {
    std::string label, spec;
    bool network = false;  ///< a weight file (decodes greedy or best-of-K)
  };
  std::vector<Entry> entries;
  int index = 0;                    ///< the chosen entry
  Decode decode = Decode::kGreedy;  ///< for network entries
  int bestK = 16;                   ///< samples of best-of-K
  /// The chosen entry is the studio's default (nothing else was asked for, remembered or
  /// picked), so it follows the kind of the scenario opened (FollowScenario). Select and
  /// a pick in the list end it.
  bool followsScenario = false;

  /// The shipped weight files found in `assetsDir`/policies/, then every classical policy.
  void Load(const std::string& assetsDir);
  /// Chooses `spec` ("slack", "cam:FILE,best=8", a bare .bin path), adding it if new.
  void Select(const std::string& spec);
  /// The policy the studio flies when none is asked for or remembered: the best shipped
  /// one for the kind of mission. Static: the pooled CAM (cam-pooled.bin: the shortest
  /// tours of every network on the default scenario); live: the live CAM (cam-live.bin,
  /// trained on reports and losses), else the other of the two (both fly any fleet size).
  /// Without them the first network installed, else slack.
  std::string DefaultSpec(MissionKind kind = MissionKind::kStatic) const;
  /// While followsScenario, chooses the default for `kind`, keeping the decoding; true
  /// when the choice changed.
  bool FollowScenario(MissionKind kind);
  /// The chosen entry, or nullptr when the list is empty.
  const Entry* current() const;
  /// The chosen policy with its decoding.
  PolicyChoice Current() const;
};

/// Guesses cam/am from a weight file's header (falls back to cam); the path made absolute.
std::string NetworkSpecFor(const std::string& weightFile);

/// "" if PolicyList::Select takes `spec` (a classical name, a network spec that
/// infer::ParseNetworkSpec reads, or a .bin path), else the problem (--policy's check).
std::string PolicySpecProblem(const std::string& spec);

/// The mission clock.
struct Playback {
  double timeH = 0.0;  ///< mission time shown
  bool playing = true;
  float speed = 1.0f;  ///< 1 = one mission minute per second

  /// Advances by `dtS` seconds of wall time while playing; stops at `endH`.
  void Advance(double dtS, double endH);
  /// Moves to the next (kForward) or previous decision of `plan` and pauses.
  enum class Direction { kBack, kForward };
  void Step(const Plan& plan, Direction direction);
};

/// The editor's tool and what is selected. kWhatIf: a live event at the playback time: a
/// click on the map reports a victim there now, a click on a UAV marks it lost now.
enum class Tool { kSelect, kAdd, kDelete, kWhatIf };
struct Selection {
  std::vector<uint8_t> tasks;  ///< per task (0-based): selected
  bool depot = false;
  /// Nothing selected, for a scenario of `numTasks` tasks.
  void Clear(int numTasks) { tasks.assign(numTasks, 0), depot = false; }
};

/// What the map is asked to do or show by panels and shortcuts (applied when it draws).
struct MapRequests {
  bool fit = true;                  ///< fit the area into the free part of the map
  std::optional<std::array<double, 2>> centerOn;  ///< km
  std::optional<share::SharedView> view;  ///< a share link's view, applied over the fit of the first frames
  bool showTours = false, showPlanned = true;  ///< MapScene's: whole tours for every UAV, planned legs
  bool showUnreported = false;      ///< MapScene's: victims not yet reported, faded
  int highlightTask = -1;           ///< task index (0-based) ringed, -1 none
  int highlightUav = -1;            ///< UAV whose row the pointer is on, -1 none
  int selectedUav = -1;             ///< UAV whose row was clicked (its tour stays shown), -1 none
};

/// The part of the screen no panel covers (pixels), gathered while the panels draw.
struct FreeRegion {
  float left = 0, right = 0, bottom = 0;
};

/// The studio's windows the View menu shows and hides.
enum class Window { kMission, kPlayback, kDetails, kEditor };
struct WindowsShown {
  std::array<bool, 4> open{true, true, true, true};  ///< by Window
  bool& operator[](Window w) { return open[static_cast<size_t>(w)]; }
};

/// The panel brought to front at start (--panel, --edit, --resume-run).
enum class Focus { kNone, kMission, kEditor, kCompare, kTraining };
/// "mission", "editor", "compare", "training"; anything else is kNone.
Focus ParseFocus(const std::string& name);

/// What a file dialog is for: a scenario to open or save, a weight file, a run's
/// checkpoint to resume, a run's metrics.jsonl to look at.
enum class FilePurpose { kOpen, kSaveAs, kWeights, kResumeRun, kMetrics, kExportWeb };

/// The training dashboard's newest weights, as the rest of the studio sees them.
struct TrainingLink {
  bool watching = false;  ///< "Watch the current policy" is on
  std::shared_ptr<const infer::Network> snapshot;
  uint64_t version = 0;   ///< changes with every new snapshot
};

/// Whether re-planning keeps a comparison row on view.
enum class Pinned { kDrop, kKeep };
/// Which way through the document's history.
enum class History { kUndo, kRedo };

/// Owned by the Studio; every member is for the UI thread.

class StudioModel {
 public:
  /// Loads settings, the policy list and the scenario the options name (problems go to
  /// `errorPopup`). Does not plan yet.
  explicit StudioModel(const StudioOptions& options);

  /// Starts a frame at ImGui time `nowS` (seconds): adopts finished plans, re-plans with
  /// a new training snapshot (at most twice a second).
  void BeginFrame(double nowS);
  /// Asks the planner for the current scenario and policy (with the training snapshot
  /// when watching).
  void Replan(Pinned pinned = Pinned::kDrop);
  /// The plan on the map: the pinned comparison row, else Improve plan's best plan, else
  /// the newest plan, if it describes the current scenario; nullptr otherwise.
  const Plan* ShownPlan() const;
  /// Improve plan: searches the current scenario with the chosen policy in the background
  /// (improver.h); the map shows its best plan as it improves. Any edit, re-plan or other
  /// scenario stops it. A problem becomes the status message.
  void StartImproving();
  /// Stops Improve plan; its best plan stays on the map until the next edit or re-plan.
  void StopImproving();
  /// The pinned row or the newest plan, whatever it describes (its error is shown).
  const Plan* RawPlan() const { return pinned ? pinned.get() : plan.get(); }

  /// Applies an edit through the document; a refusal becomes the status message.
  void Edit(const sim::Scenario& edited, const std::string& what, const std::string& mergeKey = "");
  /// An error as the status message ("Refused (move): ...").
  void Refuse(const std::string& message);
  /// A status message (not an error).
  void Note(const std::string& message);
  /// Opens scenario `index` of a file; problems go to `errorPopup`.
  void OpenFile(const std::string& path, int index);
  /// Opens a share link (a whole URL, "#v1.…" or "v1.…"): its scenario, rule set, seed,
  /// policy, playback time (paused) and view. False for a bad link: the message goes to
  /// `errorPopup` and the document stays. A policy not installed here goes to the status.
  bool OpenShareLink(const std::string& link);
  /// The share link of what is on screen (shareBase + "#v1.…"), "" if the scenario cannot
  /// be shared; `summary` says what the link holds or leaves out (a policy of one's own).
  std::string ShareLink(std::string* summary) const;
  /// Saves the dataset to `path`; problems go to `errorPopup`.
  void SaveFile(const std::string& path);
  /// Undoes or redoes one edit (a whole drag), if there is one.
  void UndoRedo(History which);
  /// Deletes the selected tasks (one undoable edit).
  void DeleteSelected();
  /// What-if at the playback time t: a victim at (x, y) km reported at t, due
  /// newTaskDeadlineH after it; or UAV `robot` lost at t. One undoable edit each; the
  /// mission before t is unchanged (the rules guarantee it), so playback goes on from t.
  void ReportVictimNow(double xKm, double yKm);
  void LoseUavNow(int robot);
  /// Where "Save as" starts: the document's file, else scenario.json / scenarios.jsonl.
  std::string DefaultSaveName() const;
  /// The document holds another scenario (a file, a dataset entry, a generated set, an
  /// undo): older plans stop describing it and no task is selected.
  void ScenarioReplaced();
  /// ScenarioReplaced for another scenario (a file, a generated set, a link; not an undo
  /// nor a dataset entry, which may hold what-if edits): the default policy follows its
  /// kind (PolicyList::FollowScenario).
  /// The note of a change of policy ("flying …"), or "".
  std::string ScenarioOpened();
  /// Writes the settings file (theme, recent files, policy, speed).
  void SaveSettingsNow();

  /// Asks the dialogs for a file (they open it at the end of the frame).
  void RequestFile(FilePurpose purpose) { fileRequest = purpose; }
  /// A file dialog is open or about to open: the map and shortcuts leave input alone.
  bool FileDialogActive() const { return fileDialogOpen || fileRequest.has_value(); }

  // Fixed at start.
  std::string assetsDir;    ///< where policies/ live
  std::string settingsDir;  ///< settings.ini and imgui.ini
  std::string shareBase;    ///< the page share links open
  bool ignoreMouse = false;  ///< screenshots: no hover, markers recorded
  bool recordMarkers = false;  ///< the map records its markers (screenshots, the web page's state)

  Settings settings;
  Document doc;                   ///< the scenario being edited
  PolicyList policies;            ///< the policy flying the map's mission
  Playback playback;
  sim::RuleSet rules = sim::RuleSet::kPaper;  ///< the rule set the map's mission flies (a share link may change it)
  uint64_t seed = 1;              ///< the map's mission's random stream (a share link may change it)
  Tool tool = Tool::kSelect;      ///< what a click on the map does
  Selection selection;
  float newTaskDeadlineH = 0.5f;  ///< deadline of a task the add tool places
  MapRequests mapRequests;
  FreeRegion freeRegion;       ///< gathered anew each frame
  std::optional<share::SharedView> shownView;  ///< the map's view, published by the map each frame
  WindowsShown windows;
  Focus focus = Focus::kNone;  ///< applies in the first two frames
  TrainingLink training;       ///< set by the Studio at the start of each frame

  // Plans.
  Planner planner;
  std::shared_ptr<const Plan> plan;    ///< newest plan of the planner
  std::shared_ptr<const Plan> pinned;  ///< a comparison row being viewed (overrides `plan`)
  uint64_t requestId = 0;              ///< the newest request
  std::string requestPolicy;           ///< its policy's label
  uint64_t structureRevision = 0;      ///< plans older than this describe another scenario
  Improver improver;                   ///< Improve plan's search
  std::optional<ImprovedPlan> improved;  ///< its newest plan (of document revision improved->plan->revision)

  // Messages.
  std::string message;  ///< last refusal or status, shown in the editor
  bool messageIsError = false;
  double messageAtS = -100;  ///< `nowS` when it was set
  std::string errorPopup;  ///< shown in the problem popup until dismissed

  std::optional<FilePurpose> fileRequest;  ///< a file dialog to open at the end of the frame
  bool fileDialogOpen = false;  ///< published by the dialogs each frame
  bool showHelp = false;        ///< the keyboard and mouse help window is open
  bool quit = false;            ///< File > Quit
  int frames = 0;               ///< frames begun
  double nowS = 0;              ///< ImGui time of this frame

 private:
  int m_linkDatasetSize = 0;      // the set size the last share link's scenario came from (authors)
  uint64_t m_watchedVersion = 0;  // the training snapshot last planned with, and when
  double m_watchedAtS = -100;
  bool m_improveAtStart = false;  // --improve, until the first plan is there
  void DropImproved();            // stops Improve plan and forgets its plan
};

}  // namespace mrta::studio
