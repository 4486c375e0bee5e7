#include "panels/training.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <sstream>

#include <signal.h>

#include <imgui.h>

#include "live/metrics_follower.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/files.h"
#include "mrta/train/library.h"
#include "mrta/train/trainer_thread.h"
#include "live/job.h"
#include "panels/widgets.h"

namespace mrta::studio {

namespace {

/// The studio's repair setting (docs/training.md#imitation): one-decision repairs of the
/// greedy missions that miss a task, 32 deviations tried (as cam-pooled.recipe).
constexpr const char* kRepairs = "imitate=deviate\nimitate_samples=32\n";

double Now() { return ImGui::GetTime(); }

/// A combo box over an enum whose options are explained when the mouse rests on it.
template <class Enum>
void ComboWithTooltip(const char* label, Enum* value, const char* items, const char* tooltip) {
  EnumCombo(label, value, items);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", tooltip);
}

const char* StateName(train::TrainerThread::State s) {
  switch (s) {
    case train::TrainerThread::State::kIdle: return "starting";
    case train::TrainerThread::State::kRunning: return "running";
    case train::TrainerThread::State::kPaused: return "paused";
    case train::TrainerThread::State::kStopped: return "stopped (checkpoint saved)";
    case train::TrainerThread::State::kDone: return "done";
    case train::TrainerThread::State::kFailed: return "failed";
  }
  return "?";
}

std::string FormatDuration(double s) {
  char buf[32];
  if (!std::isfinite(s) || s < 0) return "?";
  const int t = static_cast<int>(s + 0.5);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%dh %02dm", t / 3600, t / 60 % 60);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%dm %02ds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ds", t);
  return buf;
}

namespace fs = std::filesystem;

/// The metrics.jsonl a run directory's trainer writes now: its own, or for a recipe run
/// the newest stage's (each stage a subdirectory, a run of its own); "" if none yet.
std::string RunMetricsFile(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(fs::path(dir) / "metrics.jsonl", ec)) return (fs::path(dir) / "metrics.jsonl").string();
  std::string newest;
  fs::file_time_type newestAt{};
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const fs::path m = e.path() / "metrics.jsonl";
    const fs::file_time_type at = fs::last_write_time(m, ec);
    if (!ec && (newest.empty() || at > newestAt)) newest = m.string(), newestAt = at;
  }
  return newest;
}

/// How long the run in `dir` is, from its config.txt: for the progress bar.
struct RunLength {
  int stepsPerEpoch = 1, epochs = 1;
};
std::optional<RunLength> ReadRunLength(const std::string& dir) {
  try {
    const std::string text =
        sim::ReadWholeFile(dir + "/config.txt", {sim::kMaxTextFileBytes, sim::Pipes::kRefuse, "training configuration"});
    train::TrainConfig c;
    if (c.Apply(text).empty() && c.Check().empty()) return RunLength{std::max(1, c.instancesPerEpoch / c.batch), c.epochs};
  } catch (const std::exception&) {
    // No settings to show: the bar keeps its last length.
  }
  return std::nullopt;
}

/// The PID recorded in a run directory's lock file (train::RunLock), 0 if none.
int LockHolderPid(const std::string& dir) {
  try {
    const std::string text = sim::ReadWholeFile(dir + "/lock", {64, sim::Pipes::kRefuse, "run lock"});
    return std::atoi(text.c_str());
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

/// A prepared run, or why it could not be.
struct TrainingPanel::Launched {
  std::unique_ptr<train::TrainerThread> trainer;
  std::string error;
};

/// Following a run another process trains (FollowDir).
struct Followed {
  std::string dir;                            // the run directory
  std::unique_ptr<MetricsFollower> follower;  // its current metrics file
  double polledAt = -1;                       // Now() of the last poll
  std::string problem;                        // why the metrics cannot be read now
  int holderPid = 0;                          // the lock file's PID (a recipe stage's or the run's)
  bool holderAlive = false;                   // that process runs on this machine
  fs::file_time_type policyAt{};              // policy-last.bin's time when last read
};

struct TrainingPanel::Run {
  std::unique_ptr<train::TrainerThread> thread;
  std::optional<Followed> followed;
  Job<Launched> launcher;  // declared last: waits for a run being prepared before the thread stops
};

TrainingPanel::TrainingPanel() : m_run(std::make_unique<Run>()) {}

TrainingPanel::~TrainingPanel() = default;  // the launcher waits, then the trainer stops and saves

bool TrainingPanel::running() const {
  const train::TrainerThread* t = m_run->thread.get();
  return m_launching ||
         (t && (t->state() == train::TrainerThread::State::kRunning || t->state() == train::TrainerThread::State::kIdle));
}

std::shared_ptr<const infer::Network> TrainingPanel::Snapshot(uint64_t* version) const {
  if (version) *version = m_snapshotVersion;
  return m_snapshot;
}

void TrainingPanel::Launch(std::function<std::unique_ptr<train::TrainerThread>()> make) {
  if (m_launching) return;
  m_run->followed.reset();
  m_run->thread.reset();
  m_history = TrainingHistory();
  m_metricsSeen = 0;
  m_snapshot.reset();
  m_error.clear();
  m_launching = true;  // until Poll() adopts the result on the UI thread
  m_run->launcher.Submit([make](JobOutbox<Launched>& out) {
    Launched launched;
    try {
      launched.trainer = make();
    } catch (const std::exception& e) {
      launched.error = e.what();
    }
    if (launched.error.empty() && !launched.trainer) launched.error = "the run could not be prepared";
    out.Publish(std::move(launched));
    return Slice::kDone;
  });
}

void TrainingPanel::SetRunDir(const std::string& dir) { std::snprintf(m_dir, sizeof m_dir, "%s", dir.c_str()); }

std::string TrainingPanel::ConfigText() const {
  std::string text;
  char buf[128];
  const bool paper = m_context == infer::ContextKind::kPaper;
  text += std::string("model.model=") + infer::ModelKindName(m_model) + "\n";
  text += std::string("model.context=") + infer::ContextKindName(m_context) + "\n";
  std::snprintf(buf, sizeof buf, "model.robots=%d\n", paper ? m_robots[0] : 0);
  text += buf;
  text += std::string("model.actions=") + infer::ActionKindName(m_actions) + "\n";
  text += std::string("model.dynamic=") + infer::DynamicKindName(m_dynamic) + "\n";
  text += ImitationText(m_imitate);
  std::snprintf(buf, sizeof buf, "tasks_min=%d\ntasks_max=%d\nrobots_min=%d\nrobots_max=%d\n", m_tasks[0],
                std::max(m_tasks[0], m_tasks[1]), m_robots[0], paper ? m_robots[0] : std::max(m_robots[0], m_robots[1]));
  text += buf;
  std::snprintf(buf, sizeof buf, "epochs=%d\nbatch=%d\ninstances_per_epoch=%d\nthreads=%d\nseed=%d\n", m_epochs, m_batch,
                m_instances, m_threads, m_seed);
  text += buf;
  std::snprintf(buf, sizeof buf, "learning_rate=%g\nvalidation_instances=%d\nbaseline_instances=%d\nwarmup=%d\n", m_lr,
                m_validation, m_baselineInstances, m_warmup ? 1 : 0);
  text += buf;
  if (m_samples > 1) text += "samples=" + std::to_string(m_samples) + "\n";
  if (m_selection[0] != '\0') text += std::string("selection=") + m_selection + "\n";
  return text;
}

std::string TrainingPanel::StartNew() {
  train::TrainConfig c;
  std::string problem = c.Apply(ConfigText());
  if (problem.empty()) problem = c.Check();
  if (!problem.empty()) return m_error = problem;
  const std::string dir = m_dir;
  if (dir.empty()) return m_error = "run directory: give a directory for the new run";
  std::error_code ec;
  if (std::filesystem::exists(std::filesystem::path(dir) / "checkpoint.bin", ec)) {
    return m_error = dir + ": holds a run already; resume it or choose another directory";
  }
  m_runDirUsed = dir;
  m_stepsPerEpoch = std::max(1, c.instancesPerEpoch / c.batch);
  m_totalEpochs = c.epochs;
  Launch([c, dir] {
    return std::make_unique<train::TrainerThread>(train::LoadTrainingLibrary().NewRun(c, dir));
  });
  return "";
}

std::string TrainingPanel::ResumeDir(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::path(dir) / "checkpoint.bin", ec)) {
    return m_error = dir + "/checkpoint.bin: no checkpoint to resume";
  }
  m_runDirUsed = dir;
  const std::string overrides = ResumeOverrides(m_resumeAs);
  Launch([dir, overrides] {
    return std::make_unique<train::TrainerThread>(train::LoadTrainingLibrary().ResumeRun(dir, overrides));
  });
  return "";
}

std::string TrainingPanel::ImitationText(Imitation imitation) {
  // DAgger from a classical teacher: the network flies, the teacher labels its states.
  switch (imitation) {
    case Imitation::kNone: return "";
    case Imitation::kSlack: return "imitate=slack\nimitate_fly=policy\n";
    case Imitation::kEdf: return "imitate=edf\nimitate_fly=policy\n";
    case Imitation::kNearest: return "imitate=nearest\nimitate_fly=policy\n";
    case Imitation::kRepairs: return kRepairs;
  }
  return "";
}

std::string TrainingPanel::ResumeOverrides(ResumeAs choice) {
  switch (choice) {
    case ResumeAs::kAsItWas: return "";
    case ResumeAs::kReinforce: return "imitate=\n";
    case ResumeAs::kDaggerSlack: return ImitationText(Imitation::kSlack);
    case ResumeAs::kDaggerEdf: return ImitationText(Imitation::kEdf);
    case ResumeAs::kDaggerNearest: return ImitationText(Imitation::kNearest);
    case ResumeAs::kRepairs: return ImitationText(Imitation::kRepairs);
  }
  return "";
}

void TrainingPanel::Stop() {
  if (m_run->thread) m_run->thread->Stop();
}

void TrainingPanel::Adopt(Launched launched) {
  m_launching = false;
  if (!launched.error.empty()) {
    m_error = launched.error;
    return;
  }
  m_run->thread = std::move(launched.trainer);
  // The run's history so far (a resumed run): the metrics file as it stands now.
  std::string metrics;
  try {
    metrics = sim::ReadWholeFile(m_runDirUsed + "/metrics.jsonl", {sim::kMaxDataFileBytes, sim::Pipes::kRefuse, "metrics log"});
  } catch (const std::exception&) {
    // No history yet (a new run), or none readable: the trainer's lines follow.
  }
  std::istringstream in(metrics);
  for (std::string line; std::getline(in, line);) m_history.Add(line);
  m_stepsAtStart = std::max(0, m_history.lastStep);  // "step" counts completed steps
  if (const std::optional<RunLength> length = ReadRunLength(m_runDirUsed)) {
    m_stepsPerEpoch = length->stepsPerEpoch, m_totalEpochs = length->epochs;
  }
  m_metricsSeen = 0;
  m_startedAt = Now();
  m_run->thread->Start();
}

std::string TrainingPanel::FollowDir(const std::string& dir) {
  if (running()) return m_error = "a run is training in this studio: stop it before following another";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return m_error = dir + ": no such run directory";
  if (!fs::exists(fs::path(dir) / "config.txt", ec) && !fs::exists(fs::path(dir) / "recipe.txt", ec)) {
    return m_error = dir + ": holds no training run (no config.txt or recipe.txt)";
  }
  m_run->thread.reset();
  m_run->followed.emplace();
  m_run->followed->dir = dir;
  m_runDirUsed = dir;
  m_history = TrainingHistory();
  m_snapshot.reset();
  m_error.clear();
  m_startedAt = Now();
  m_stepsAtStart = 0;  // set again by the first poll that reads the file
  return "";
}

void TrainingPanel::StopFollowing() { m_run->followed.reset(); }

std::string TrainingPanel::following() const { return m_run->followed ? m_run->followed->dir : ""; }

/// Reads what the followed run wrote since the last poll (twice a second at most).
void TrainingPanel::PollFollowed() {
  Followed& f = *m_run->followed;
  if (f.polledAt >= 0 && Now() - f.polledAt < 0.5) return;
  f.polledAt = Now();
  const std::string file = RunMetricsFile(f.dir);
  if (file.empty()) {
    f.problem = "no metrics.jsonl yet";
    return;
  }
  if (!f.follower || f.follower->path() != file) f.follower = std::make_unique<MetricsFollower>(file);  // a new stage
  MetricsFollower::Update u = f.follower->Poll();
  f.problem = u.error;
  if (u.restarted) m_history = TrainingHistory();
  for (const std::string& line : u.lines) m_history.Add(line);
  const std::string runDir = fs::path(file).parent_path().string();
  if (u.restarted) {
    if (const std::optional<RunLength> length = ReadRunLength(runDir)) {
      m_stepsPerEpoch = length->stepsPerEpoch, m_totalEpochs = length->epochs;
    }
    m_startedAt = Now();
    m_stepsAtStart = std::max(0, m_history.lastStep);
  }
  f.holderPid = LockHolderPid(runDir);
  if (f.holderPid == 0) f.holderPid = LockHolderPid(f.dir);
  f.holderAlive = f.holderPid > 0 && (::kill(f.holderPid, 0) == 0 || errno == EPERM);
  // The run's newest weights (written atomically at each epoch's end), for "Watch".
  std::error_code ec;
  const fs::path policy = fs::path(runDir) / "policy-last.bin";
  const fs::file_time_type at = fs::last_write_time(policy, ec);
  if (m_watch && !ec && at != f.policyAt) {
    try {
      m_snapshot = std::make_shared<const infer::Network>(infer::WeightFile::Read(policy.string()));
      ++m_snapshotVersion;
      f.policyAt = at;
    } catch (const std::exception& e) {
      f.problem = e.what();  // tried again at the next poll
    }
  }
}

void TrainingPanel::Poll() {
  if (std::optional<Launched> launched = m_run->launcher.Poll()) Adopt(std::move(*launched));
  if (m_run->followed) PollFollowed();
  if (!m_run->thread) return;
  m_lines.clear();
  m_metricsSeen = m_run->thread->MetricsSince(m_metricsSeen, &m_lines);
  for (const std::string& l : m_lines) m_history.Add(l);
  if (!m_lines.empty()) {
    auto snap = m_run->thread->Snapshot();
    if (snap && snap != m_snapshot) {
      m_snapshot = std::move(snap);
      ++m_snapshotVersion;
    }
  }
  if (m_run->thread->state() == train::TrainerThread::State::kFailed && m_error.empty()) m_error = m_run->thread->Error();
}

void TrainingPanel::Draw() {
  const bool active = running() || (m_run->thread && m_run->thread->state() == train::TrainerThread::State::kPaused);
  if (ImGui::CollapsingHeader("Run configuration", active ? 0 : ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::BeginDisabled(active);
    DrawConfiguration();
    ImGui::EndDisabled();
  }

  ImGui::Separator();
  ImGui::BeginDisabled(active);
  if (ImGui::Button("Start new run")) StartNew();
  ImGui::SameLine();
  if (ImGui::Button("Resume run dir")) ResumeDir(m_dir);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(150);
  ComboWithTooltip("as", &m_resumeAs,
                   "it was\0REINFORCE\0DAgger from slack\0DAgger from edf\0DAgger from nearest\0repairs\0",
                   "what the resumed run trains with from its next step:\n"
                   "as it was, REINFORCE with the greedy-rollout baseline, imitation\n"
                   "of a classical policy at the network's states (DAgger), or of the\n"
                   "network's own cheapest of greedy + 8 sampled missions (t = 0.5)");
  ImGui::SameLine();
  if (ImGui::Button("Browse...")) m_fileRequest = FilePurpose::kResumeRun;
  ImGui::SameLine();
  if (m_run->followed) {
    if (ImGui::Button("Stop following")) StopFollowing();
  } else if (ImGui::Button("Follow run dir")) {
    FollowDir(m_dir);
  }
  if (ImGui::IsItemHovered()) {
    ImGui::SetTooltip("Shows a run another process trains in the run dir (mrta train, a\n"
                      "data-parallel run's rank 0) as it goes, read-only");
  }
  ImGui::EndDisabled();
  if (m_run->followed) {
    const Followed& f = *m_run->followed;
    const double age = f.follower && f.follower->modifiedAt() > 0
                           ? std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() -
                                 f.follower->modifiedAt()
                           : NAN;
    const std::string who = f.holderAlive ? "trained by PID " + std::to_string(f.holderPid)
                                          : std::string("no trainer of it runs on this machine");
    ImGui::Text("following %s: %s; last written %s ago", f.dir.c_str(), who.c_str(), FormatDuration(age).c_str());
    if (!f.problem.empty()) ImGui::TextColored(kErrorText, "%s", f.problem.c_str());
  }
  if (m_run->thread) {
    const auto state = m_run->thread->state();
    ImGui::SameLine();
    if (state == train::TrainerThread::State::kRunning) {
      if (ImGui::Button("Pause")) m_run->thread->Pause();
    } else if (state == train::TrainerThread::State::kPaused) {
      if (ImGui::Button("Resume")) m_run->thread->Resume();
    }
    ImGui::SameLine();
    ImGui::BeginDisabled(state == train::TrainerThread::State::kStopped || state == train::TrainerThread::State::kDone ||
                         state == train::TrainerThread::State::kFailed);
    if (ImGui::Button("Stop")) m_run->thread->Stop();
    ImGui::EndDisabled();
    ImGui::Text("%s: %s", m_runDirUsed.c_str(), StateName(state));
  } else if (m_launching) {
    ImGui::Text("%s: preparing the run (validation and baseline sets)...", m_runDirUsed.c_str());
  }
  if (!m_error.empty()) ImGui::TextColored(kErrorText, "%s", m_error.c_str());
  ImGui::Checkbox("Watch the current policy on the map", &m_watch);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Re-plans the scenario on the map with the trainer's latest weights");
  DrawProgress();
}

void TrainingPanel::DrawConfiguration() {
  ImGui::SetNextItemWidth(120);
  EnumCombo("model", &m_model, "CAM\0AM\0");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(120);
  ComboWithTooltip("context", &m_context, "paper\0pooled\0",
                   "paper: the decoder context of the paper, tied to one fleet size\n"
                   "pooled: robot features pooled, any fleet size");
  ImGui::SetNextItemWidth(120);
  ComboWithTooltip("actions", &m_actions, "rules\0timely\0",
                   "rules: every node the rules allow (the paper)\n"
                   "timely: only tasks reached before their deadline, and the depot");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(120);
  ComboWithTooltip("dynamic features", &m_dynamic, "none\0slack\0rivals\0last\0",
                   "none: static node embeddings only (the paper)\n"
                   "slack: each node's distance and slack at every decision\n"
                   "rivals: also whether another UAV would get there sooner, in time\n"
                   "last: also whether no other UAV can get there in time at all");
  ImGui::SetNextItemWidth(200);
  ImGui::DragInt2("tasks (min, max)", m_tasks, 1, 2, 2000);
  ImGui::SetNextItemWidth(200);
  if (m_context == infer::ContextKind::kPaper) {
    ImGui::DragInt("UAVs", &m_robots[0], 0.2f, 1, 200);
  } else {
    ImGui::DragInt2("UAVs (min, max)", m_robots, 0.2f, 1, 200);
  }
  ImGui::SetNextItemWidth(120);
  ImGui::DragInt("epochs", &m_epochs, 0.2f, 1, 10000);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(100);
  ImGui::DragInt("batch", &m_batch, 0.5f, 1, 10000);
  ImGui::SetNextItemWidth(120);
  ImGui::DragInt("instances / epoch", &m_instances, 10, 1, 1000000);
  ImGui::SetNextItemWidth(120);
  ImGui::InputFloat("learning rate", &m_lr, 0, 0, "%.2e");
  ImGui::SetNextItemWidth(120);
  ImGui::DragInt("validation set", &m_validation, 5, 1, 100000);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(100);
  ImGui::DragInt("baseline set", &m_baselineInstances, 5, 2, 100000);
  ImGui::SetNextItemWidth(120);
  ImGui::DragInt("threads", &m_threads, 0.1f, 0, 64);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(100);
  ImGui::DragInt("seed", &m_seed, 1, 0, 1 << 30);
  ImGui::Checkbox("exponential-baseline warm-up epoch", &m_warmup);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(120);
  ComboWithTooltip("imitate", &m_imitate, "no (REINFORCE)\0slack\0edf\0nearest\0repairs\0",
                   "no: REINFORCE with the greedy-rollout baseline (the paper)\n"
                   "a classical policy: learn its choices at the states the network\n"
                   "reaches (DAgger); then resume the run as REINFORCE\n"
                   "repairs: where a greedy mission misses a task, learn the one\n"
                   "changed decision that saves it (fine-tuning a trained policy)");
  ImGui::SetNextItemWidth(120);
  ImGui::DragInt("samples per instance", &m_samples, 0.1f, 1, 64);
  if (ImGui::IsItemHovered()) {
    ImGui::SetTooltip("1: REINFORCE against the greedy-rollout baseline (the paper)\n"
                      "K > 1: each instance flown K times, each mission's baseline the\n"
                      "mean of the other K - 1 (must divide the batch)");
  }
  ImGui::SetNextItemWidth(-110);
  ImGui::InputText("selection set", m_selection, sizeof m_selection);
  if (ImGui::IsItemHovered()) {
    ImGui::SetTooltip("scenario files that pick the best policy instead of the validation\n"
                      "set, comma-separated, each optionally :R robots, e.g.\n"
                      "sel200.jsonl:10,sel500.jsonl:20 (docs/training.md)");
  }
  if (ImGui::Button("Paper settings")) {
    m_model = infer::ModelKind::kCam, m_context = infer::ContextKind::kPaper, m_actions = infer::ActionKind::kRules;
    m_dynamic = infer::DynamicKind::kNone, m_imitate = Imitation::kNone;
    m_tasks[0] = m_tasks[1] = 200, m_robots[0] = m_robots[1] = 20;
    m_batch = 100, m_instances = 10000, m_validation = 1000, m_baselineInstances = 1000, m_lr = 1e-4f, m_epochs = 100;
    m_samples = 1, m_selection[0] = '\0';
  }
  ImGui::SameLine();
  if (ImGui::Button("Quick demo")) {
    m_tasks[0] = m_tasks[1] = 50, m_robots[0] = m_robots[1] = 5, m_batch = 50, m_instances = 2000;
    m_validation = 200, m_baselineInstances = 200, m_epochs = 20;
  }
  ImGui::SetNextItemWidth(-90);
  ImGui::InputText("run dir", m_dir, sizeof m_dir);
}

/// The progress bar with the ETA and the run's charts.
void TrainingPanel::DrawProgress() {
  const TrainingHistory& h = m_history;
  const int total = m_stepsPerEpoch * m_totalEpochs;
  const int done = std::max(0, h.lastStep);  // completed steps
  const double elapsed = Now() - m_startedAt;
  const int stepsHere = done - m_stepsAtStart;
  const double eta = stepsHere > 0 ? elapsed / stepsHere * (total - done) : NAN;
  char overlay[128];
  std::snprintf(overlay, sizeof overlay, "epoch %d / %d, step %d / %d, ETA %s", std::max(0, h.lastEpoch) + (h.lastStep >= 0),
                m_totalEpochs, done, total, FormatDuration(eta).c_str());
  ImGui::ProgressBar(total > 0 ? std::min(1.0f, static_cast<float>(done) / total) : 0.0f, ImVec2(-1, 0), overlay);
  ImGui::Text("%.1f instances/s   best validation cost %.5f   baseline replaced %zu times", h.lastRate,
              h.bestValidation, h.replacements.size());

  DrawTrainingCharts(h);
}

}  // namespace mrta::studio
