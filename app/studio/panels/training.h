// The training dashboard (a tab of the Details window): configure a run, start, pause,
// resume and stop it on the trainer's own thread (or resume a run directory), and watch
// its metrics as live charts. The run's Trainer is built on a job (a few seconds); the UI
// thread only copies new metric lines and the latest weight snapshot.
//
// Two implementations, chosen in CMake: training.cpp (the desktop: the trainer, loaded
// from the LibTorch plugin) and training_viewer.cpp (the web: no trainer, the charts of
// a metrics.jsonl the user opens, and how to train on the desktop). The metric history
// and the charts are common (training_history.cpp). The desktop also follows a run that
// another process trains, from its run directory (live/metrics_follower.h).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "draw/charts.h"
#include "mrta/infer/config.h"
#include "mrta/infer/network.h"
#include "studio_model.h"

namespace mrta::train {
class TrainerThread;
struct Metric;
}

namespace mrta::studio {

/// The metric history of a run, as chart series (x = training step).
struct TrainingHistory {
  Series cost{"cost", IM_COL32(90, 170, 255, 255), {}, {}};
  Series baseline{"baseline", IM_COL32(255, 150, 60, 255), {}, {}};
  Series loss{"loss", IM_COL32(200, 120, 255, 255), {}, {}};
  Series gradNorm{"grad norm", IM_COL32(120, 220, 120, 255), {}, {}};
  Series gradClipped{"clipped", IM_COL32(240, 240, 120, 255), {}, {}};
  Series rate{"instances/s", IM_COL32(100, 220, 220, 255), {}, {}};
  Series entropy{"entropy", IM_COL32(230, 130, 160, 255), {}, {}};
  Series imitation{"imitation accuracy", IM_COL32(250, 200, 90, 255), {}, {}};  ///< imitating steps only
  Series valCost{"validation cost", IM_COL32(255, 110, 110, 255), {}, {}};
  Series valCompletion{"validation completion %", IM_COL32(120, 230, 140, 255), {}, {}};
  std::vector<double> replacements;  ///< steps at which the baseline was replaced
  int epochs = 0;                    ///< epoch lines seen
  int lastEpoch = -1, lastStep = -1;
  double lastRate = 0;
  double bestValidation = 0;

  /// Adds one metrics.jsonl line (bad lines are ignored); returns false if unparsable.
  bool Add(const std::string& jsonLine);
  /// Adds one metric record (train::ParseMetric's).
  void Add(const train::Metric& metric);
};

/// The run's charts (cost, validation, loss, gradient norm, entropy, imitation, rate).
void DrawTrainingCharts(const TrainingHistory& history);

class TrainingPanel {
 public:
  /// What a resumed run trains with from its next step ("Resume run dir ... as").
  enum class ResumeAs { kAsItWas, kReinforce, kDaggerSlack, kDaggerEdf, kDaggerNearest, kRepairs };

  TrainingPanel();
  /// Stops the run (saving a checkpoint); waits for a run being prepared.
  ~TrainingPanel();

  /// Draws the dashboard's window content.
  void Draw();
  /// Polls the trainer (call once per frame, even when the panel is hidden).
  void Poll();

  /// The newest weights, or nullptr; `version` changes with every new snapshot.
  std::shared_ptr<const infer::Network> Snapshot(uint64_t* version) const;
  /// "Watch the current policy" is on.
  bool watching() const { return m_watch; }
  /// A run is being prepared, or training (not paused, stopped or finished).
  bool running() const;
  /// Starts a new run / resumes one (what the buttons do). Returns "" or the problem.
  std::string StartNew();
  /// The new run's config text (TrainConfig::Apply input) from the panel's fields.
  std::string ConfigText() const;
  std::string ResumeDir(const std::string& dir);
  void Stop();
  /// What "Resume run dir" changes (Trainer::Resume overrides) for each ResumeAs.
  static std::string ResumeOverrides(ResumeAs choice);
  const TrainingHistory& history() const { return m_history; }
  /// Sets the run directory field.
  void SetRunDir(const std::string& dir);
  /// A file the panel asked for (reading clears it): kResumeRun, a run's checkpoint.bin
  /// (the studio calls ResumeDir with its directory), or kMetrics (OpenMetrics).
  std::optional<FilePurpose> TakeFileRequest() { return std::exchange(m_fileRequest, std::nullopt); }
  /// Shows the metrics file `path` (a run's metrics.jsonl) without a run: "" or the
  /// problem (also shown in the panel). Refused while a run is active.
  std::string OpenMetrics(const std::string& path);
  /// Follows the run in `dir` that another process trains (`mrta train` in a terminal, a
  /// data-parallel run's rank 0): its metrics.jsonl (a recipe run's newest stage's) is
  /// read again as it grows, twice a second, and with "Watch the current policy" its
  /// policy-last.bin is flown whenever it changes. "" or the problem. Refused while this
  /// studio trains; starting or resuming a run here stops following.
  std::string FollowDir(const std::string& dir);
  void StopFollowing();
  /// The followed run's directory, "" when none.
  std::string following() const;

 private:
  /// What the trainer learns from (the "imitate" combo box, in its order).
  enum class Imitation { kNone, kSlack, kEdf, kNearest, kRepairs };
  /// A prepared run, or why it could not be (training.cpp).
  struct Launched;
  /// The run's trainer and the job preparing it (training.cpp), or nothing (the viewer).
  struct Run;
  static std::string ImitationText(Imitation imitation);
  void Launch(std::function<std::unique_ptr<train::TrainerThread>()> make);
  void Adopt(Launched launched);
  void DrawConfiguration();
  void DrawProgress();
  void PollFollowed();  // training.cpp: the desktop follows run directories

  // Configuration fields.
  infer::ModelKind m_model = infer::ModelKind::kCam;
  infer::ContextKind m_context = infer::ContextKind::kPaper;
  infer::ActionKind m_actions = infer::ActionKind::kRules;
  infer::DynamicKind m_dynamic = infer::DynamicKind::kNone;
  Imitation m_imitate = Imitation::kNone;
  ResumeAs m_resumeAs = ResumeAs::kAsItWas;
  int m_tasks[2] = {50, 50}, m_robots[2] = {5, 5};
  int m_epochs = 20, m_batch = 50, m_instances = 2000, m_threads = 1, m_seed = 1234;
  int m_validation = 200, m_baselineInstances = 200;
  float m_lr = 1e-4f;
  bool m_warmup = false;
  int m_samples = 1;            // sampled missions per instance (1: greedy-rollout baseline)
  char m_selection[1024] = "";  // selection= (FILE[:R],...), empty: the validation set decides
  char m_dir[512] = "runs/studio";

  // The run.
  bool m_launching = false;  // a run is being prepared
  std::string m_error, m_runDirUsed;
  size_t m_metricsSeen = 0;
  TrainingHistory m_history;
  int m_stepsPerEpoch = 1, m_totalEpochs = 1;
  double m_startedAt = 0;
  int m_stepsAtStart = 0;
  bool m_watch = false;
  std::optional<FilePurpose> m_fileRequest;
  std::shared_ptr<const infer::Network> m_snapshot;
  uint64_t m_snapshotVersion = 0;
  std::vector<std::string> m_lines;
  std::unique_ptr<Run> m_run;  // declared last: waits for a run being prepared before the rest goes
};

}  // namespace mrta::studio
