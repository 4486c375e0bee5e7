// TrainConfig: key=value text and its checks (docs/training.md#settings).
#include "mrta/train/config.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mrta/eval/parallel.h"
#include "mrta/sim/numbers.h"
#include "mrta/sim/policy.h"

namespace mrta::train {

std::vector<SelectionEntry> ParseSelection(const std::string& text) {
  std::vector<SelectionEntry> out;
  if (text.empty()) return out;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    SelectionEntry e;
    e.path = item;
    const size_t colon = item.rfind(':');
    if (colon != std::string::npos) {
      const std::string count = item.substr(colon + 1);
      e.path = item.substr(0, colon);
      char* end = nullptr;
      const long r = std::strtol(count.c_str(), &end, 10);
      e.robots = !count.empty() && *end == '\0' && r >= 1 && r <= 1000 ? static_cast<int>(r) : -1;
    }
    out.push_back(e);
  }
  if (text.back() == ',') out.push_back({});
  return out;
}

namespace {

/// The entries of lr_steps, or "" and the problem.
std::vector<std::pair<int, double>> ParseLrSteps(const std::string& text, std::string* problem) {
  std::vector<std::pair<int, double>> out;
  if (text.empty()) return out;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    const size_t colon = item.find(':');
    char* end = nullptr;
    const long epoch = colon == std::string::npos ? -1 : std::strtol(item.c_str(), &end, 10);
    const bool epochOk = colon != std::string::npos && end == item.c_str() + colon && epoch >= 0 && epoch <= 1000000;
    const std::string rateText = colon == std::string::npos ? "" : item.substr(colon + 1);
    const double rate = std::strtod(rateText.c_str(), &end);
    if (!epochOk || rateText.empty() || *end != '\0' || !(rate > 0) || !std::isfinite(rate)) {
      *problem = "lr_steps=" + text + ": each entry is EPOCH:RATE (a whole epoch >= 0, a rate > 0), got '" + item + "'";
      return {};
    }
    if (!out.empty() && epoch <= out.back().first) {
      *problem = "lr_steps=" + text + ": the epochs must increase";
      return {};
    }
    out.push_back({static_cast<int>(epoch), rate});
  }
  if (text.back() == ',') *problem = "lr_steps=" + text + ": an entry is empty";
  return out;
}

}  // namespace

double TrainConfig::LearningRateAt(int epoch) const {
  std::string problem;
  double rate = learningRate;
  for (const auto& [from, r] : ParseLrSteps(lrSteps, &problem)) {
    if (from <= epoch) rate = r;
  }
  return lrDecay == 1.0 ? rate : rate * std::pow(lrDecay, epoch);
}

std::string TrainConfig::ToText() const {
  std::ostringstream o;
  std::istringstream model(this->model.ToText());
  for (std::string line; std::getline(model, line);) o << "model." << line << "\n";
  o << "tasks_min=" << tasksMin << "\ntasks_max=" << tasksMax << "\nrobots_min=" << robotsMin
    << "\nrobots_max=" << robotsMax << "\nrules=" << sim::RuleSetName(rules) << "\nepochs=" << epochs
    << "\nbatch=" << batch << "\ninstances_per_epoch=" << instancesPerEpoch << "\nlearning_rate=" << learningRate
    << "\ngrad_clip=" << gradClip << "\nbaseline_instances=" << baselineInstances
    << "\nbaseline_p_value=" << baselinePValue << "\nwarmup=" << (warmup ? 1 : 0) << "\nwarmup_beta=" << warmupBeta
    << "\nvalidation_instances=" << validationInstances << "\nseed=" << seed << "\nthreads=" << threads << "\n";
  if (lrDecay != 1.0) o << "lr_decay=" << lrDecay << "\n";
  if (!lrSteps.empty()) o << "lr_steps=" << lrSteps << "\n";
  if (samples != 1) o << "samples=" << samples << "\n";
  if (accumulate != 1) o << "accumulate=" << accumulate << "\n";
  if (distTimeoutS != 300) o << "dist_timeout=" << distTimeoutS << "\n";
  if (!init.empty()) o << "init=" << init << "\n";
  if (!selection.empty()) o << "selection=" << selection << "\n";
  if (!selectionReference.empty()) o << "selection_reference=" << selectionReference << "\n";
  if (selectionWin) o << "selection_rule=win\n";
  if (!imitate.empty()) o << "imitate=" << imitate << "\n";
  if (!imitate.empty() || !imitateFlyTeacher) o << "imitate_fly=" << (imitateFlyTeacher ? "teacher" : "policy") << "\n";
  if (imitate == "deviate") o << "imitate_samples=" << imitateSamples << "\n";
  if (imitateRobotsMin > 0) o << "imitate_robots_min=" << imitateRobotsMin << "\n";
  if (imitateRobotsMax > 0) o << "imitate_robots_max=" << imitateRobotsMax << "\n";
  if (!imitateOthers.empty()) o << "imitate_others=" << imitateOthers << "\n";
  if (dynamicShare > 0) {
    o << "dynamic_share=" << dynamicShare << "\ndynamic_generator=" << dynamicGenerator
      << "\ndynamic_known=" << dynamicKnown << "\ndynamic_losses=" << dynamicLosses
      << "\ndynamic_waves=" << dynamicWaves << "\n";
  }
  return o.str();
}

std::string TrainConfig::Apply(const std::string& text) {
  std::istringstream in(text);
  std::string modelText = model.ToText();
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const size_t eq = line.find('=');
    if (eq == std::string::npos) return "config line '" + line + "' is not key=value";
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (key.rfind("model.", 0) == 0) {
      modelText += key.substr(6) + "=" + value + "\n";  // later lines win in FromText
      continue;
    }
    char* end = nullptr;
    const double num = std::strtod(value.c_str(), &end);
    const bool isNum = !value.empty() && *end == '\0' && std::isfinite(num);
    auto integer = [&](int* field) {
      int64_t v = 0;
      const std::string problem = sim::ParseWholeNumber(value, -1000000000, 1000000000, &v);
      if (!problem.empty()) return "config " + key + "=" + value + " is not an integer: " + problem;
      *field = static_cast<int>(v);
      return std::string();
    };
    auto real = [&](double* field) {
      if (!isNum) return "config " + key + "=" + value + " is not a number";
      *field = num;
      return std::string();
    };
    std::string err;
    int flag = 0;
    if (key == "tasks_min") err = integer(&tasksMin);
    else if (key == "tasks_max") err = integer(&tasksMax);
    else if (key == "robots_min") err = integer(&robotsMin);
    else if (key == "robots_max") err = integer(&robotsMax);
    else if (key == "rules") err = sim::ParseRuleSet(value, &rules) ? "" : "config rules=" + value + " is not paper or authors-code";
    else if (key == "epochs") err = integer(&epochs);
    else if (key == "batch") err = integer(&batch);
    else if (key == "samples") err = integer(&samples);
    else if (key == "instances_per_epoch") err = integer(&instancesPerEpoch);
    else if (key == "learning_rate") err = real(&learningRate);
    else if (key == "lr_decay") err = real(&lrDecay);
    else if (key == "lr_steps") lrSteps = value;
    else if (key == "accumulate") err = integer(&accumulate);
    else if (key == "grad_clip") err = real(&gradClip);
    else if (key == "baseline_instances") err = integer(&baselineInstances);
    else if (key == "baseline_p_value") err = real(&baselinePValue);
    else if (key == "warmup") err = integer(&flag), warmup = flag != 0;
    else if (key == "warmup_beta") err = real(&warmupBeta);
    else if (key == "validation_instances") err = integer(&validationInstances);
    else if (key == "seed") {
      const std::string problem = sim::ParseWholeNumber(value, UINT64_MAX, &seed);
      if (!problem.empty()) err = "config seed=" + value + " is not a seed: " + problem;
    }
    else if (key == "threads") err = integer(&threads);
    else if (key == "dist_timeout") err = real(&distTimeoutS);
    else if (key == "init") init = value;
    else if (key == "selection") selection = value;
    else if (key == "selection_reference") selectionReference = value;
    else if (key == "selection_rule") {
      if (value != "mean" && value != "win") return "config selection_rule=" + value + " is not mean or win";
      selectionWin = value == "win";
    }
    else if (key == "imitate") imitate = value;
    else if (key == "imitate_fly") {
      if (value != "teacher" && value != "policy") return "config imitate_fly=" + value + " is not teacher or policy";
      imitateFlyTeacher = value == "teacher";
    }
    else if (key == "imitate_samples") err = integer(&imitateSamples);
    else if (key == "imitate_robots_min") err = integer(&imitateRobotsMin);
    else if (key == "imitate_robots_max") err = integer(&imitateRobotsMax);
    else if (key == "imitate_others") imitateOthers = value;
    else if (key == "dynamic_share") err = real(&dynamicShare);
    else if (key == "dynamic_generator") dynamicGenerator = value;
    else if (key == "dynamic_known") err = real(&dynamicKnown);
    else if (key == "dynamic_losses") err = real(&dynamicLosses);
    else if (key == "dynamic_waves") err = integer(&dynamicWaves);
    else return "unknown config key '" + key + "'";
    if (!err.empty()) return err;
  }
  const std::string problem = model.FromText(modelText);
  if (!problem.empty()) return problem;
  return Check();
}

namespace {

/// "" if `spec` names a teacher, else what it must be. A network spec's file and options
/// are read when the run is set up (Trainer::Impl::Setup), so that a config stays
/// loadable (for --resume with new teachers) when a teacher file has moved.
std::string TeacherProblem(const std::string& spec) {
  if (sim::MakeClassicalPolicy(spec) || spec.rfind("cam:", 0) == 0 || spec.rfind("am:", 0) == 0) return "";
  std::string names;
  for (const std::string& n : sim::ClassicalPolicyNames()) names += (names.empty() ? "" : ", ") + n;
  return "a classical policy (" + names + ") or a network policy (cam:FILE, am:FILE)";
}

}  // namespace

std::string TrainConfig::Check() const {
  if (tasksMin < 2 || tasksMax < tasksMin || tasksMax > 5000) return "tasks_min..tasks_max must be within 2..5000";
  if (robotsMin < 1 || robotsMax < robotsMin || robotsMax > 1000) return "robots_min..robots_max must be within 1..1000";
  if (model.context == infer::ContextKind::kPaper && (robotsMin != model.robots || robotsMax != model.robots)) {
    return "a paper-context model flies exactly model.robots=" + std::to_string(model.robots) +
           " robots: set robots_min = robots_max = model.robots (or use model.context=pooled)";
  }
  if (epochs < 1 || batch < 1 || instancesPerEpoch < batch) return "need epochs >= 1 and instances_per_epoch >= batch >= 1";
  if (!(distTimeoutS > 0)) return "dist_timeout must be a positive number of seconds";
  if (!(learningRate > 0) || !(gradClip > 0)) return "learning_rate and grad_clip must be > 0";
  if (!(lrDecay > 0 && lrDecay <= 1)) return "lr_decay must be in (0, 1]";
  std::string stepsProblem;
  ParseLrSteps(lrSteps, &stepsProblem);
  if (!stepsProblem.empty()) return stepsProblem;
  if (samples < 1 || batch % samples != 0) return "samples must be >= 1 and divide batch";
  if (accumulate < 1 || (instancesPerEpoch / batch) % accumulate != 0) {
    return "accumulate=" + std::to_string(accumulate) + " must be >= 1 and divide the batches per epoch (" +
           std::to_string(instancesPerEpoch / batch) + ")";
  }
  for (const SelectionEntry& e : ParseSelection(selection)) {
    if (e.path.empty()) return "selection=" + selection + ": an entry has no file";
    if (e.robots < 0) return "selection=" + selection + ": robots after ':' must be a whole number >= 1";
  }
  if (selectionWin && selectionReference.empty()) return "selection_rule=win needs selection_reference=";
  if (!selectionReference.empty()) {
    if (selection.empty()) return "selection_reference=" + selectionReference + " needs selection=";
    if (!sim::MakeClassicalPolicy(selectionReference)) {
      return "selection_reference=" + selectionReference + " is not a classical policy";
    }
  }
  if (samples > 1 && (warmup || (!imitate.empty() && ((imitateRobotsMin == 0 && imitateRobotsMax == 0) || !imitateOthers.empty())))) {
    return "samples > 1 replaces the baseline: no warmup, no imitate (unless imitate_robots_min/max leave REINFORCE "
           "steps, without imitate_others)";
  }
  if (baselineInstances < 2 || validationInstances < 1) return "need baseline_instances >= 2 and validation_instances >= 1";
  if (!(baselinePValue > 0 && baselinePValue < 1)) return "baseline_p_value must be in (0, 1)";
  if (!(warmupBeta >= 0 && warmupBeta < 1)) return "warmup_beta must be in [0, 1)";
  if (!imitate.empty() && imitate != "deviate") {
    const std::string problem = TeacherProblem(imitate);
    if (!problem.empty()) return "imitate=" + imitate + " is not deviate, " + problem;
  }
  if (!imitateOthers.empty() && warmup) return "warmup=1 needs REINFORCE steps, and imitate_others leaves none";
  if (!imitateOthers.empty()) {
    if (imitateRobotsMin == 0 && imitateRobotsMax == 0) {
      return "imitate_others=" + imitateOthers + " needs imitate_robots_min= or imitate_robots_max=";
    }
    const std::string problem = TeacherProblem(imitateOthers);
    if (!problem.empty()) return "imitate_others=" + imitateOthers + " is not " + problem;
  }
  if (imitateSamples < 1 || imitateSamples > 1024) return "imitate_samples must be within 1..1024";
  if (imitateRobotsMin < 0 || imitateRobotsMin > 1000) return "imitate_robots_min must be within 0..1000";
  if (imitateRobotsMin > 0 && imitate.empty()) return "imitate_robots_min needs imitate=";
  if (imitateRobotsMax < 0 || imitateRobotsMax > 1000) return "imitate_robots_max must be within 0..1000";
  if (imitateRobotsMax > 0 && imitate.empty()) return "imitate_robots_max needs imitate=";
  if (imitateRobotsMax > 0) {
    // The range [min, max] must hold some of the fleets and leave some out.
    const int lo = std::max(imitateRobotsMin, robotsMin), hi = std::min(imitateRobotsMax, robotsMax);
    if (lo > hi || (imitateRobotsMin <= robotsMin && imitateRobotsMax >= robotsMax)) {
      return "imitate_robots_min=" + std::to_string(imitateRobotsMin) + " .. imitate_robots_max=" +
             std::to_string(imitateRobotsMax) + " must split the fleets " + std::to_string(robotsMin) + " .. " +
             std::to_string(robotsMax) + ": hold some and leave some out";
    }
  } else if (imitateRobotsMin > 0 && (imitateRobotsMin <= robotsMin || imitateRobotsMin > robotsMax)) {
    return "imitate_robots_min=" + std::to_string(imitateRobotsMin) + " must split the fleets: within robots_min + 1 = " +
           std::to_string(robotsMin + 1) + " .. robots_max = " + std::to_string(robotsMax) + " (0: every step imitates)";
  }
  if (!(dynamicShare >= 0 && dynamicShare <= 1)) return "dynamic_share must be within 0..1";
  if (dynamicShare > 0) {
    if (dynamicGenerator != "paper" && dynamicGenerator != "flood") {
      return "dynamic_generator=" + dynamicGenerator + " is not paper or flood";
    }
    if (!(dynamicKnown >= 0 && dynamicKnown <= 1)) return "dynamic_known must be within 0..1";
    if (!(dynamicLosses >= 0 && dynamicLosses <= 1000)) return "dynamic_losses must be within 0..1000 UAVs per mission";
    if (dynamicWaves < 0 || dynamicWaves > 1000) return "dynamic_waves must be within 0..1000 (0: exact report times)";
    if (model.kind != infer::ModelKind::kCam) {
      // The AM's encoder normalises over the batch in training, and the rollouts of a
      // dynamic batch encode with the Eigen network (running statistics).
      return "dynamic_share > 0 trains CAM only (model.model=cam): the AM's batch-normalised encoder has no "
             "per-known-set pass";
    }
  }
  return model.Check();
}

bool TrainConfig::ResumableKey(const std::string& key) {
  for (const char* k : {"learning_rate", "lr_decay", "lr_steps", "epochs", "threads", "dist_timeout", "imitate", "imitate_fly",
                        "imitate_samples", "imitate_robots_min", "imitate_robots_max", "imitate_others", "selection",
                        "selection_reference", "selection_rule"}) {
    if (key == k) return true;
  }
  return false;
}

std::string TrainConfig::ResumableKeys() {
  return "learning_rate, lr_decay, lr_steps, epochs, threads, dist_timeout, the selection keys and the imitate_* keys";
}

bool InSplit(const TrainConfig& c, int robots) {
  return robots >= c.imitateRobotsMin && (c.imitateRobotsMax == 0 || robots <= c.imitateRobotsMax);
}

int ThreadsOf(const TrainConfig& c) { return eval::ResolveThreads(c.threads); }

}  // namespace mrta::train
