// The training tab of a build without the trainer (the web page): training needs
// LibTorch, which only the desktop has, so this tab shows the learning curves of a run's
// metrics.jsonl that the user opens (read-only) and says how to train on the desktop.
#include <cstdio>

#include <imgui.h>

#include "panels/training.h"
#include "panels/widgets.h"

namespace mrta::studio {

/// Nothing runs here.
struct TrainingPanel::Run {};

TrainingPanel::TrainingPanel() : m_run(std::make_unique<Run>()) {}

TrainingPanel::~TrainingPanel() = default;

bool TrainingPanel::running() const { return false; }

std::shared_ptr<const infer::Network> TrainingPanel::Snapshot(uint64_t* version) const {
  if (version) *version = m_snapshotVersion;
  return nullptr;
}

void TrainingPanel::Poll() {}

void TrainingPanel::SetRunDir(const std::string& dir) { std::snprintf(m_dir, sizeof m_dir, "%s", dir.c_str()); }

std::string TrainingPanel::ResumeDir(const std::string& dir) {
  return m_error = dir + ": training runs on the desktop only (mrta train --resume " + dir + ")";
}

void TrainingPanel::Stop() {}

std::string TrainingPanel::FollowDir(const std::string& dir) {
  return m_error = dir + ": following a training run needs the desktop studio (it reads the run directory)";
}

void TrainingPanel::StopFollowing() {}

std::string TrainingPanel::following() const { return ""; }

void TrainingPanel::Draw() {
  ImGui::TextWrapped(
      "Training needs LibTorch, which runs on the desktop only. Train there with the command line "
      "or the desktop studio's training tab, then open the run's metrics.jsonl here to see its "
      "learning curves, and its weight file (the Mission panel's Weight file...) to fly it.");
  ImGui::Spacing();
  ImGui::TextDisabled("mrta train --out runs/my-cam --set epochs=10");
  ImGui::TextDisabled("mrta train --recipe assets/policies/recipes/cam.recipe --out runs/cam");
  ImGui::TextDisabled("mrta train --resume runs/my-cam");
  ImGui::Spacing();
  if (ImGui::Button("Open metrics.jsonl...")) m_fileRequest = FilePurpose::kMetrics;
  if (!m_runDirUsed.empty()) {
    ImGui::SameLine();
    ImGui::Text("%s: %d steps, %d epochs", m_runDirUsed.c_str(), m_history.lastStep + 1, m_history.epochs);
  }
  if (!m_error.empty()) ImGui::TextColored(kErrorText, "%s", m_error.c_str());
  if (m_runDirUsed.empty()) return;
  const TrainingHistory& h = m_history;
  ImGui::Text("%.1f instances/s   best validation cost %.5f   baseline replaced %zu times", h.lastRate,
              h.bestValidation, h.replacements.size());
  DrawTrainingCharts(h);
}

}  // namespace mrta::studio
