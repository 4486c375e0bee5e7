// What both training tabs share (training.h): the metric history of a run, read with
// the trainer's own typed reader (train::ParseMetric), its charts, and opening a
// metrics.jsonl to look at without a run.
#include <algorithm>
#include <cmath>
#include <fstream>

#include <imgui.h>

#include "mrta/train/metrics.h"
#include "panels/training.h"

namespace mrta::studio {

namespace {

/// Appends (x, y) to a series.
void Push(Series* s, double x, double y) {
  s->x.push_back(x);
  s->y.push_back(y);
}

}  // namespace

bool TrainingHistory::Add(const std::string& line) {
  train::Metric metric;
  if (!train::ParseMetric(line, &metric)) return false;
  Add(metric);
  return true;
}

void TrainingHistory::Add(const train::Metric& metric) {
  if (metric.IsStep()) {
    const train::StepMetrics& m = metric.step;
    const double step = static_cast<double>(m.step);
    Push(&cost, step, m.cost);
    Push(&baseline, step, m.baselineCost);
    Push(&loss, step, m.loss);
    Push(&gradNorm, step, m.gradNorm);
    Push(&gradClipped, step, m.gradNormClipped);
    Push(&rate, step, m.instancesPerS);
    Push(&entropy, step, m.entropy);
    if (std::isfinite(m.imitationAccuracy)) Push(&imitation, step, m.imitationAccuracy);
    lastEpoch = m.epoch;
    lastStep = static_cast<int>(m.step);
    if (std::isfinite(m.instancesPerS)) lastRate = m.instancesPerS;
    return;
  }
  const train::EpochMetrics& m = metric.epoch;
  const double step = static_cast<double>(m.step);
  Push(&valCost, step, m.validationCost);
  Push(&valCompletion, step, m.validationCompletion);
  if (m.baselineReplaced) replacements.push_back(step);
  if (std::isfinite(m.bestValidationCost)) bestValidation = m.bestValidationCost;
  ++epochs;
  lastEpoch = m.epoch;
}

void DrawTrainingCharts(const TrainingHistory& h) {
  const float w = ImGui::GetContentRegionAvail().x;
  const float ch = 150;
  LineChart("cost", "training cost vs baseline (per step)", {&h.cost, &h.baseline}, ImVec2(w, ch), h.replacements, "step");
  LineChart("val", "validation cost (per epoch)", {&h.valCost}, ImVec2(w, ch), h.replacements, "step");
  LineChart("valc", "validation completion % (per epoch)", {&h.valCompletion}, ImVec2(w, ch), h.replacements, "step");
  LineChart("loss", "loss", {&h.loss}, ImVec2(w, ch), h.replacements, "step");
  LineChart("grad", "gradient norm (before and after clipping)", {&h.gradNorm, &h.gradClipped}, ImVec2(w, ch), {}, "step");
  LineChart("entropy", "policy entropy (nats per decision)", {&h.entropy}, ImVec2(w, ch), h.replacements, "step");
  if (!h.imitation.y.empty()) {
    LineChart("imitation", "imitation accuracy (greedy choice = the teacher's label)", {&h.imitation}, ImVec2(w, ch), {},
              "step");
  }
  LineChart("rate", "instances per second", {&h.rate}, ImVec2(w, ch), {}, "step");
  ImGui::TextDisabled("Orange dashes: baseline replaced (one-sided paired t-test).");
}

std::string TrainingPanel::OpenMetrics(const std::string& path) {
  if (running()) return m_error = "a run is active: stop it before opening another run's metrics";
  std::ifstream in(path);
  if (!in) return m_error = path + ": cannot be read";
  TrainingHistory history;
  int lines = 0, read = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    ++lines;
    read += history.Add(line) ? 1 : 0;
  }
  // A file with no metric line at all is not a run's metrics (a scenario file, say).
  if (read == 0) {
    return m_error = path + ": no training metrics in it (" + std::to_string(lines) +
                     " lines; expected a run's metrics.jsonl of {\"type\":\"step\"|\"epoch\",...} lines)";
  }
  m_history = std::move(history);
  m_runDirUsed = path;
  m_error.clear();
  m_stepsAtStart = std::max(0, m_history.lastStep);
  return "";
}

}  // namespace mrta::studio
