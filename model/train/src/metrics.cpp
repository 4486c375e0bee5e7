// Metrics lines: writing and reading the typed record (metrics.h).
#include "mrta/train/metrics.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "mrta/sim/files.h"

namespace mrta::train {

namespace {

using Field = std::pair<std::string, double>;

/// {"type":TYPE, fields...}: whole numbers exactly, others to 10 significant digits,
/// non-finite values as null.
std::string Json(const std::vector<Field>& fields, const char* type) {
  std::string s = std::string("{\"type\":\"") + type + "\"";
  char buf[64];
  for (const auto& [k, v] : fields) {
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9007199254740992.0) {
      std::snprintf(buf, sizeof buf, "%.0f", v);  // whole numbers (counts, steps) exactly
    } else if (std::isfinite(v)) {
      std::snprintf(buf, sizeof buf, "%.10g", v);
    } else {
      std::snprintf(buf, sizeof buf, "null");
    }
    s += std::string(",\"") + k + "\":" + buf;
  }
  return s + "}";
}

double Flag(bool b) { return b ? 1.0 : 0.0; }

}  // namespace

double EpochMetrics::Seconds() const {
  double s = 0;
  for (double t : {timeSamplingS, timeBaselineS, timeForwardBackwardS, timeOptimizerS, timeBaselineTestS}) {
    if (std::isfinite(t)) s += t;
  }
  return s;
}

Metric MakeMetric(const StepMetrics& m) {
  Metric out;
  out.kind = Metric::Kind::kStep;
  out.step = m;
  std::vector<Field> fields = {
      {"epoch", m.epoch}, {"step", static_cast<double>(m.step)}, {"batch", m.batch}, {"tasks", m.tasks},
      {"robots", m.robots}, {"cost", m.cost}, {"baseline_cost", m.baselineCost}, {"loss", m.loss},
      {"grad_norm", m.gradNorm}, {"grad_norm_clipped", m.gradNormClipped}, {"lr", m.learningRate},
      {"entropy", m.entropy}, {"instances_per_s", m.instancesPerS},
      {"imitation_accuracy", m.imitationAccuracy}, {"imitation_missions", m.imitationMissions}};
  if (m.worldSize > 1) fields.insert(fields.end(), {{"world_size", m.worldSize}, {"communication_s", m.communicationS}});
  out.json = Json(fields, "step");
  return out;
}

Metric MakeMetric(const EpochMetrics& m) {
  std::vector<Field> fields = {
      {"epoch", m.epoch}, {"step", static_cast<double>(m.step)}, {"candidate_cost", m.candidateCost},
      {"baseline_cost", m.baselineCost}, {"p_value", m.pValue}, {"baseline_replaced", Flag(m.baselineReplaced)},
      {"validation_cost", m.validationCost}, {"validation_completion", m.validationCompletion},
      {"best_validation_cost", m.bestValidationCost}, {"policy_best", Flag(m.policyBest)},
      {"time_sampling_s", m.timeSamplingS}, {"time_baseline_s", m.timeBaselineS},
      {"time_forward_backward_s", m.timeForwardBackwardS}, {"time_optimizer_s", m.timeOptimizerS},
      {"time_baseline_test_s", m.timeBaselineTestS}};
  if (m.worldSize > 1) fields.insert(fields.end(), {{"world_size", m.worldSize}, {"time_communication_s", m.timeCommunicationS}});
  if (!m.selection.empty()) {
    fields.push_back({"selection_cost", m.selectionCost});
    if (m.selectionWin) {
      fields.push_back({"selection_min_win", m.selectionMinWin});
      fields.push_back({"best_selection_min_win", m.bestSelection});
    } else {
      fields.push_back({"best_selection_cost", m.bestSelection});
    }
    for (size_t i = 0; i < m.selection.size(); ++i) {
      fields.push_back({"selection_cost_" + std::to_string(i), m.selection[i].cost});
      fields.push_back({"selection_missions_" + std::to_string(i), static_cast<double>(m.selection[i].missions)});
    }
    if (m.hasReference) {
      fields.push_back({"selection_beats_reference", Flag(m.beatsReference)});
      for (size_t i = 0; i < m.selection.size(); ++i) {
        fields.push_back({"reference_cost_" + std::to_string(i), m.selection[i].referenceCost});
        fields.push_back({"reference_missions_" + std::to_string(i), static_cast<double>(m.selection[i].referenceMissions)});
        fields.push_back({"selection_win_" + std::to_string(i), m.selection[i].win});
      }
    }
  }
  Metric out;
  out.kind = Metric::Kind::kEpoch;
  out.epoch = m;
  out.json = Json(fields, "epoch");
  return out;
}

bool ParseMetric(const std::string& line, Metric* out) {
  const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return false;
  const auto type = j.find("type");
  if (type == j.end() || !type->is_string()) return false;
  auto num = [&](const std::string& key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : kNoValue;
  };
  auto whole = [&](const std::string& key) {
    const double v = num(key);
    return std::isfinite(v) ? static_cast<int64_t>(v) : int64_t{0};
  };
  Metric m;
  m.json = line;
  if (*type == "step") {
    m.kind = Metric::Kind::kStep;
    StepMetrics& s = m.step;
    s.epoch = static_cast<int>(whole("epoch"));
    s.step = whole("step");
    s.batch = static_cast<int>(whole("batch"));
    s.tasks = static_cast<int>(whole("tasks"));
    s.robots = static_cast<int>(whole("robots"));
    s.cost = num("cost");
    s.baselineCost = num("baseline_cost");
    s.loss = num("loss");
    s.gradNorm = num("grad_norm");
    s.gradNormClipped = num("grad_norm_clipped");
    s.learningRate = num("lr");
    s.entropy = num("entropy");
    s.instancesPerS = num("instances_per_s");
    s.imitationAccuracy = num("imitation_accuracy");
    s.imitationMissions = num("imitation_missions");
    s.worldSize = j.contains("world_size") ? static_cast<int>(whole("world_size")) : 1;
    s.communicationS = num("communication_s");
  } else if (*type == "epoch") {
    m.kind = Metric::Kind::kEpoch;
    EpochMetrics& e = m.epoch;
    e.epoch = static_cast<int>(whole("epoch"));
    e.step = whole("step");
    e.candidateCost = num("candidate_cost");
    e.baselineCost = num("baseline_cost");
    e.pValue = num("p_value");
    e.baselineReplaced = num("baseline_replaced") == 1.0;
    e.validationCost = num("validation_cost");
    e.validationCompletion = num("validation_completion");
    e.bestValidationCost = num("best_validation_cost");
    e.policyBest = num("policy_best") == 1.0;
    e.timeSamplingS = num("time_sampling_s");
    e.timeBaselineS = num("time_baseline_s");
    e.timeForwardBackwardS = num("time_forward_backward_s");
    e.timeOptimizerS = num("time_optimizer_s");
    e.timeBaselineTestS = num("time_baseline_test_s");
    e.worldSize = j.contains("world_size") ? static_cast<int>(whole("world_size")) : 1;
    e.timeCommunicationS = num("time_communication_s");
    e.selectionCost = num("selection_cost");
    e.selectionWin = j.contains("selection_min_win");
    e.selectionMinWin = num("selection_min_win");
    e.bestSelection = e.selectionWin ? num("best_selection_min_win") : num("best_selection_cost");
    e.hasReference = j.contains("selection_beats_reference");
    e.beatsReference = num("selection_beats_reference") == 1.0;
    for (size_t i = 0; j.contains("selection_cost_" + std::to_string(i)); ++i) {
      const std::string n = std::to_string(i);
      SelectionMetrics s;
      s.cost = num("selection_cost_" + n);
      s.missions = static_cast<int>(whole("selection_missions_" + n));
      s.referenceCost = num("reference_cost_" + n);
      s.referenceMissions = static_cast<int>(whole("reference_missions_" + n));
      s.win = num("selection_win_" + n);
      e.selection.push_back(s);
    }
  } else {
    return false;
  }
  *out = std::move(m);
  return true;
}

std::vector<Metric> ReadMetricsFile(const std::string& path) {
  std::vector<Metric> out;
  std::string text;
  try {
    text = sim::ReadWholeFile(path, {sim::kMaxDataFileBytes, sim::Pipes::kRead, "metrics log"});  // bounded, never blocked
  } catch (const std::exception&) {
    return out;
  }
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    Metric m;
    if (ParseMetric(line, &m)) out.push_back(std::move(m));
  }
  return out;
}

}  // namespace mrta::train
