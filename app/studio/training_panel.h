// The training dashboard: configure a run, start, pause, resume and stop it on the
// trainer's own thread (or resume a run directory), and watch its metrics as live
// charts. The UI thread only copies new metric lines and the latest weight snapshot.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "charts.h"
#include "mrta/infer/network.h"

namespace mrta::train {
class TrainerThread;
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
};

class TrainingPanel {
 public:
  TrainingPanel();
  ~TrainingPanel();

  /// Draws the dashboard's window content.
  void Draw();
  /// Polls the trainer (call once per frame, even when the panel is hidden).
  void Poll();

  /// The newest weights, or nullptr; `version` changes with every new snapshot.
  std::shared_ptr<const infer::Network> Snapshot(uint64_t* version) const;
  /// "Watch the current policy" is on.
  bool watching() const { return m_watch; }
  bool running() const;
  /// Starts a new run / resumes one (what the buttons do). Returns "" or the problem.
  std::string StartNew();
  /// The new run's config text (TrainConfig::Apply input) from the panel's fields.
  std::string ConfigText() const;
  std::string ResumeDir(const std::string& dir);
  void Stop();
  /// What "Resume run dir" changes (Trainer::Resume overrides), by the "resume as" choice:
  /// 0 the run as it was, 1 REINFORCE, 2-4 DAgger from slack, edf, nearest, 5 self-imitation.
  static std::string ResumeOverrides(int choice);
  const TrainingHistory& history() const { return m_history; }
  /// Run directory text field.
  char* runDir() { return m_dir; }
  /// The user asked to browse for a run to resume (the studio opens its file dialog and
  /// calls ResumeDir with the chosen checkpoint's directory). Reading clears it.
  bool TakeBrowseRequest() { return std::exchange(m_browse, false); }

 private:
  void Launch(std::function<std::unique_ptr<train::TrainerThread>()> make);

  // Configuration fields.
  int m_model = 0, m_context = 0;  // cam/am, paper/pooled
  int m_actions = 0, m_dynamic = 0;  // rules/timely, none/slack/rivals/last (DynamicKind order)
  int m_imitate = 0;                 // no, slack, edf, nearest, self
  int m_resumeAs = 0;                // ResumeOverrides' choice
  int m_tasks[2] = {50, 50}, m_robots[2] = {5, 5};
  int m_epochs = 20, m_batch = 50, m_instances = 2000, m_threads = 1, m_seed = 1234;
  int m_validation = 200, m_baselineInstances = 200;
  float m_lr = 1e-4f;
  bool m_warmup = false;
  int m_samples = 1;            // sampled missions per instance (1: greedy-rollout baseline)
  char m_selection[1024] = "";  // selection= (FILE[:R],...), empty: the validation set decides
  char m_dir[512] = "runs/studio";

  // The run.
  std::unique_ptr<train::TrainerThread> m_thread;
  std::thread m_launcher;  // builds the Trainer (a few seconds) off the UI thread
  std::atomic<bool> m_launching{false};
  mutable std::mutex m_mutex;  // guards m_launched / m_launchError
  std::unique_ptr<train::TrainerThread> m_launched;
  std::string m_launchError, m_error, m_runDirUsed;
  size_t m_metricsSeen = 0;
  TrainingHistory m_history;
  int m_stepsPerEpoch = 1, m_totalEpochs = 1;
  double m_startedAt = 0;
  int m_stepsAtStart = 0;
  bool m_watch = false;
  bool m_browse = false;
  std::shared_ptr<const infer::Network> m_snapshot;
  uint64_t m_snapshotVersion = 0;
  std::vector<std::string> m_lines;
};

}  // namespace mrta::studio
