// mrta report: regenerates, from the shipped policies and the authors' test sets, a
// Markdown report with gnuplot figures: learning curves (the paper's Fig. 4), box plots
// at 200 tasks (Fig. 5), cost and completion against the task count (Fig. 6), harder
// settings and decision times.
//
// [SECTION] index: options and helpers | policies and metrics logs | evaluation |
// data files and the gnuplot script | the Markdown | the subcommand.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>
#include <tuple>

#include "cli/commands.h"
#include "cli/common.h"
#include "cli/progress.h"
#include "shipped_policies.h"
#include "mrta/infer/weights.h"
#include "mrta/eval/evaluate.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"

namespace mrta::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// [SECTION] options and helpers

struct ReportOptions {
  std::string out;
  std::string policies = "assets/policies";
  int scenarios = 100;
  int best = 16;
  /// Sampling temperatures of best-of-K: one row per temperature.
  std::vector<double> temperatures = {1.0, 0.5};
  int threads = 0;
};

/// The sampling seed of every stochastic policy (as `mrta eval`'s default).
constexpr uint64_t kSeed = 1;
/// The authors' test sets: their generator with numpy's seed 1234, 100 scenarios.
constexpr int kAuthorsScenarios = 100;
/// Missions timed per policy for the decision-time table.
constexpr int kTimedMissions = 20;

std::string Fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Fmt(const char* format, ...) {
  va_list args, again;
  va_start(args, format);
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  std::string out(n > 0 ? n : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, format, again);
  va_end(again);
  return out;
}

/// Mean and the half-width of its 95 % confidence interval, 1.96 sd / sqrt(n).
struct MeanCi {
  double mean = 0.0;
  double half = 0.0;
};

MeanCi Ci95(const std::vector<double>& v) {
  MeanCi r;
  if (v.empty()) return r;
  for (double x : v) r.mean += x;
  r.mean /= v.size();
  if (v.size() < 2) return r;
  double ss = 0.0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.half = 1.96 * std::sqrt(ss / (v.size() - 1)) / std::sqrt(static_cast<double>(v.size()));
  return r;
}

/// A Markdown table. `align` has a letter per column, 'l' or 'r'; missing letters mean
/// 'r' (the default: the first column left-aligned, the others right-aligned).
std::string MdTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                    const std::string& align = "l") {
  std::string out = "|", rule = "|";
  for (size_t c = 0; c < header.size(); ++c) {
    out += " " + header[c] + " |";
    rule += c < align.size() && align[c] == 'l' ? " --- |" : " ---: |";
  }
  out += "\n" + rule + "\n";
  for (const auto& row : rows) {
    out += "|";
    for (const std::string& cell : row) out += " " + cell + " |";
    out += "\n";
  }
  return out;
}

/// The first line a shell command prints, "" if it fails or prints nothing.
std::string CommandLine(const std::string& command) {
  std::FILE* pipe = popen((command + " 2>/dev/null").c_str(), "r");
  if (!pipe) return "";
  char line[256] = {0};
  const bool got = std::fgets(line, sizeof line, pipe) != nullptr;
  const int status = pclose(pipe);
  std::string s = got && status == 0 ? line : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

/// The full path of `program` on PATH, "" if absent.
std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "";
  for (size_t at = 0; at <= dirs.size();) {
    const size_t end = std::min(dirs.find(':', at), dirs.size());
    const std::string dir = end > at ? dirs.substr(at, end - at) : ".";
    const std::string candidate = dir + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0 && !fs::is_directory(candidate)) return candidate;
    at = end + 1;
  }
  return "";
}

/// This process's command line, shell-quoted where needed (Linux's /proc), else `fallback`.
std::string InvokedCommand(const std::string& fallback) {
  std::string raw;
  try {
    raw = sim::ReadWholeFile("/proc/self/cmdline");
  } catch (const std::exception&) {
    return fallback;
  }
  std::string out;
  for (size_t at = 0; at < raw.size();) {
    const size_t end = std::min(raw.find('\0', at), raw.size());
    std::string arg = raw.substr(at, end - at);
    at = end + 1;
    if (arg.empty() || arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./:=,+-@%") !=
                           std::string::npos) {
      std::string quoted = "'";
      for (char c : arg) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
      arg = quoted + "'";
    }
    out += (out.empty() ? "" : " ") + arg;
  }
  return out.empty() ? fallback : out;
}

// [SECTION] policies and metrics logs

/// One of the shipped network policy files the report looks for, and its training log.
struct NetworkFile {
  std::string role;   ///< app::ShippedPolicy::role: the file's base name
  std::string label;  ///< app::ShippedPolicy::label
  std::string path;
  bool present = false;
  infer::ModelConfig config;
  std::string metricsPath;
  bool metricsPresent = false;
};

/// One complete epoch of a training log (NaN where a field is absent).
struct EpochRow {
  int epoch = 0;
  double validationCost = NAN, validationCompletion = NAN, meanStepCost = NAN;
  double candidateCost = NAN, baselineCost = NAN, replaced = NAN, seconds = NAN;
};

/// The number after "key": in a flat JSON object line as the trainer writes it.
double JsonNumber(const std::string& line, const std::string& key) {
  const std::string pattern = "\"" + key + "\":";
  const size_t at = line.find(pattern);
  if (at == std::string::npos) return NAN;
  const char* begin = line.c_str() + at + pattern.size();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  return end == begin ? NAN : v;
}

/// The complete epochs of a trainer's metrics.jsonl, in order, with the mean step cost of
/// each. Lines that are neither steps nor epochs (or a half-written last line) are skipped.
std::vector<EpochRow> ReadMetrics(const std::string& path) {
  const std::string text = sim::ReadWholeFile(path);
  std::map<int, std::pair<double, int>> stepCost;
  std::map<int, EpochRow> epochs;
  for (size_t at = 0; at < text.size();) {
    const size_t end = std::min(text.find('\n', at), text.size());
    const std::string line = text.substr(at, end - at);
    at = end + 1;
    const double epoch = JsonNumber(line, "epoch");
    if (std::isnan(epoch) || line.empty() || line.back() != '}') continue;
    if (line.find("\"type\":\"step\"") != std::string::npos) {
      const double cost = JsonNumber(line, "cost");
      if (std::isnan(cost)) continue;
      auto& [sum, count] = stepCost[static_cast<int>(epoch)];
      sum += cost;
      ++count;
    } else if (line.find("\"type\":\"epoch\"") != std::string::npos) {
      EpochRow r;
      r.epoch = static_cast<int>(epoch);
      r.validationCost = JsonNumber(line, "validation_cost");
      r.validationCompletion = JsonNumber(line, "validation_completion");
      r.candidateCost = JsonNumber(line, "candidate_cost");
      r.baselineCost = JsonNumber(line, "baseline_cost");
      r.replaced = JsonNumber(line, "baseline_replaced");
      r.seconds = 0.0;
      for (const char* part : {"time_sampling_s", "time_baseline_s", "time_forward_backward_s", "time_optimizer_s",
                               "time_baseline_test_s"}) {
        r.seconds += JsonNumber(line, part);
      }
      epochs[r.epoch] = r;
    }
  }
  std::vector<EpochRow> out;
  for (auto& [epoch, row] : epochs) {
    const auto it = stepCost.find(epoch);
    if (it != stepCost.end()) row.meanStepCost = it->second.first / it->second.second;
    out.push_back(row);
  }
  return out;
}

/// Looks for the shipped weight files (app::kShippedPolicies: cam.bin, am.bin, …, and their
/// .metrics.jsonl) in `dir`. Throws if `dir` is not a directory or holds none of them; a file that exists but
/// is not a valid weight file is an error (WeightError names it).
std::vector<NetworkFile> FindNetworks(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error("--policies " + dir + ": not a directory");
  std::vector<NetworkFile> out;
  for (const app::ShippedPolicy& shipped : app::kShippedPolicies) {
    NetworkFile n;
    n.role = shipped.role;
    n.label = shipped.label;
    n.path = dir + "/" + n.role + ".bin";
    n.metricsPath = dir + "/" + n.role + ".metrics.jsonl";
    n.present = fs::is_regular_file(n.path);
    n.metricsPresent = fs::is_regular_file(n.metricsPath);
    if (n.present) n.config = infer::WeightFile::Read(n.path).config;
    out.push_back(n);
  }
  if (std::none_of(out.begin(), out.end(), [](const NetworkFile& n) { return n.present; })) {
    std::string names;
    for (const NetworkFile& n : out) names += (names.empty() ? "" : ", ") + n.role + ".bin";
    throw std::runtime_error("--policies " + dir + ": none of " + names + " is there");
  }
  return out;
}

std::string Describe(const infer::ModelConfig& c) {
  std::string s = std::string(infer::ModelKindName(c.kind)) + ", " + infer::ContextKindName(c.context) + " context";
  if (c.context == infer::ContextKind::kPaper) s += Fmt(" (%d UAVs)", c.robots);
  if (c.actions == infer::ActionKind::kTimely) s += ", timely actions";
  if (c.dynamic == infer::DynamicKind::kSlack) s += ", dynamic slack features";
  if (c.dynamic == infer::DynamicKind::kRivals) s += ", dynamic slack and rival features";
  if (c.dynamic == infer::DynamicKind::kLast) s += ", dynamic slack, rival and last-chance features";
  if (c.dynamic == infer::DynamicKind::kCover) s += ", dynamic slack, rival, last-chance and cover features";
  if (c.fleet == infer::FleetCode::kHat) s += ", a hat code of the fleet size";
  return s;
}

// [SECTION] evaluation

/// A policy of the report: a label for tables and figures, and the policy itself.
struct Candidate {
  std::string label;
  std::shared_ptr<const sim::Policy> policy;
  const NetworkFile* network = nullptr;  ///< null for a classical policy
};

/// The classical policies, then each present network greedily and, with `bestOf`, the
/// CAM networks best-of-K and the rules-action networks flown with timely actions.
std::vector<Candidate> Candidates(const std::vector<NetworkFile>& networks, const ReportOptions& opt, bool bestOf,
                                  int bestThreads) {
  std::vector<Candidate> out;
  for (const std::string& name : sim::ClassicalPolicyNames()) out.push_back({name, MakePolicy(name), nullptr});
  for (const NetworkFile& n : networks) {
    if (!n.present) continue;
    const std::string spec = std::string(infer::ModelKindName(n.config.kind)) + ":" + n.path;
    out.push_back({n.label, MakePolicy(spec), &n});
    if (bestOf && n.config.kind == infer::ModelKind::kCam) {
      for (size_t i = 0; i < opt.temperatures.size(); ++i) {
        const double t = opt.temperatures[i];
        if (std::find(opt.temperatures.begin(), opt.temperatures.begin() + i, t) != opt.temperatures.begin() + i) continue;
        out.push_back({n.label + Fmt(" best-of-%d", opt.best) + (t == 1.0 ? std::string() : Fmt(", t=%g", t)),
                       MakePolicy(spec + Fmt(",best=%d,t=%g,threads=%d", opt.best, t, bestThreads)), &n});
      }
    }
    if (bestOf && n.config.actions == infer::ActionKind::kRules) {
      // Ablation: the same weights choosing only timely actions (docs/model.md), untrained for it.
      out.push_back({n.label + ", timely actions", MakePolicy(spec + ",actions=timely"), &n});
    }
  }
  return out;
}

/// A test set: the authors' scenarios of `tasks` tasks, flown by `robots` UAVs.
struct Setting {
  int tasks = 200;
  int robots = 20;
};

/// Flies every (setting, policy) once and remembers the result.
class Evaluator {
 public:
  struct Result {
    bool ran = false;
    std::string why;  ///< when not run: why the policy cannot fly this setting
    std::vector<sim::MissionRecord> records;
    sim::Summary summary;
  };

  explicit Evaluator(const ReportOptions& opt) : m_opt(opt) {}

  /// The authors' test set of `tasks` tasks flown by `robots` UAVs: with at most 100
  /// scenarios, the first ones of the published set (which draws all depots first, so a
  /// smaller count would give other scenarios), else the generator with that count.
  const std::vector<std::shared_ptr<const sim::Problem>>& Problems(Setting s) {
    auto& problems = m_problems[{s.tasks, s.robots}];
    if (!problems.empty()) return problems;
    sim::GeneratorSpec spec;
    spec.generator = "authors";
    spec.seed = 1234;
    spec.tasks = s.tasks;
    spec.count = std::max(m_opt.scenarios, kAuthorsScenarios);
    spec.fleet.robots = s.robots;
    std::vector<sim::Scenario> scenarios = sim::GenerateAuthors(spec);
    scenarios.resize(m_opt.scenarios);
    for (sim::Scenario& sc : scenarios) problems.push_back(std::make_shared<const sim::Problem>(sc, sim::RuleSet::kPaper));
    return problems;
  }

  const Result& Get(Setting s, const Candidate& c) {
    Result& r = m_results[{s.tasks, s.robots, c.label}];
    if (r.ran || !r.why.empty()) return r;
    // A paper context is tied to its fleet size; the network refuses any other.
    if (c.network && c.network->config.context == infer::ContextKind::kPaper && c.network->config.robots != s.robots) {
      r.why = Fmt("paper context built for %d UAVs", c.network->config.robots);
      return r;
    }
    const auto& problems = Problems(s);
    ProgressBar bar(Fmt("%dx%d %s", s.tasks, s.robots, c.label.c_str()), static_cast<int>(problems.size()));
    try {
      r.records = eval::EvaluatePolicy(problems, *c.policy, kSeed, m_opt.threads, eval::DecisionRecord::kDrop,
                                      [&](int done, int) { bar.Update(done); });
    } catch (const std::invalid_argument& e) {
      if (!c.network) throw;
      r.why = e.what();
      return r;
    }
    r.summary = sim::Summarize(r.records);
    r.ran = true;
    return r;
  }

  /// Every mission flown, one CSV row each.
  std::string Csv() const {
    std::string out = "tasks,robots,policy,scenario,cost,completed,completion_pct,distance_km,decisions,wall_ms\n";
    for (const auto& [key, r] : m_results) {
      const auto& [tasks, robots, label] = key;
      for (size_t i = 0; i < r.records.size(); ++i) {
        const sim::Outcome& o = r.records[i].outcome;
        out += Fmt("%d,%d,\"%s\",%zu,%.6f,%d,%.4f,%.4f,%d,%.4f\n", tasks, robots, label.c_str(), i, o.cost, o.completed,
                   100.0 * o.completed / o.tasks, o.distanceKm, o.decisions, r.records[i].wallMs);
      }
    }
    return out;
  }

 private:
  const ReportOptions& m_opt;
  std::map<std::pair<int, int>, std::vector<std::shared_ptr<const sim::Problem>>> m_problems;
  std::map<std::tuple<int, int, std::string>, Result> m_results;
};

std::vector<double> Costs(const Evaluator::Result& r) {
  std::vector<double> v;
  for (const sim::MissionRecord& m : r.records) v.push_back(m.outcome.cost);
  return v;
}

std::vector<double> CompletionsPct(const Evaluator::Result& r) {
  std::vector<double> v;
  for (const sim::MissionRecord& m : r.records) v.push_back(100.0 * m.outcome.completed / m.outcome.tasks);
  return v;
}

/// Single-thread medians of one policy on a few missions.
struct Timing {
  double decisionUs = 0.0;  ///< one Choose()
  double beginMs = 0.0;     ///< Begin(): a network's encoding; best-of-K flies its samples here
  double missionMs = 0.0;   ///< the whole mission, simulator steps included
  double decisions = 0.0;   ///< mean per mission
};

Timing TimePolicy(const sim::Policy& proto, const std::vector<std::shared_ptr<const sim::Problem>>& problems) {
  const auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  std::unique_ptr<sim::Policy> policy = proto.Clone();
  std::vector<double> decision, begin, mission;
  for (size_t i = 0; i < problems.size(); ++i) {
    sim::Mission m(problems[i]);
    sim::Rng rng = sim::Rng::ForStream(kSeed, i);
    const auto t0 = Clock::now();
    policy->Begin(m, rng);
    begin.push_back(ms(t0, Clock::now()));
    while (!m.Done()) {
      const auto a = Clock::now();
      const int node = policy->Choose(m, rng);
      decision.push_back(1e3 * ms(a, Clock::now()));
      m.Step(node);
    }
    mission.push_back(ms(t0, Clock::now()));
  }
  return {sim::Median(decision), sim::Median(begin), sim::Median(mission),
          static_cast<double>(decision.size()) / problems.size()};
}

// [SECTION] data files and the gnuplot script

constexpr const char* kLearningPng = "fig4_learning.png";
constexpr const char* kBoxPng = "fig5_boxplots.png";
constexpr const char* kScalingPng = "fig6_scaling.png";
constexpr int kScalingTasks[] = {50, 100, 150, 200};

std::string Number(double v) { return std::isnan(v) ? "NaN" : Fmt("%.6g", v); }

/// learning_ROLE.dat: one row per complete epoch.
std::string LearningData(const std::vector<EpochRow>& rows) {
  std::string out = "# epoch validation_cost validation_completion_pct mean_step_cost candidate_cost baseline_cost "
                    "baseline_replaced epoch_s\n";
  for (const EpochRow& r : rows) {
    out += Fmt("%d", r.epoch);
    for (double v : {r.validationCost, r.validationCompletion, r.meanStepCost, r.candidateCost, r.baselineCost,
                     r.replaced, r.seconds}) {
      out += " " + Number(v);
    }
    out += "\n";
  }
  return out;
}

/// One column per policy, one row per scenario (box_cost.dat, box_completion.dat).
std::string Columns(const std::vector<std::string>& labels, const std::vector<std::vector<double>>& columns) {
  std::string out = "#";
  for (const std::string& l : labels) out += " \"" + l + "\"";
  out += "\n";
  for (size_t row = 0; !columns.empty() && row < columns[0].size(); ++row) {
    for (size_t c = 0; c < columns.size(); ++c) out += (c ? " " : "") + Number(columns[c][row]);
    out += "\n";
  }
  return out;
}

/// What the report knows of a policy label: its colour in every figure, and what the
/// paper and reference-notes.md report for it at 200 tasks and 20 UAVs ("" if nothing).
struct Look {
  const char* colour;
  const char* published;
};

Look LookOf(const std::string& label) {
  static const std::map<std::string, Look> kLooks = {
      {"random", {"#7f7f7f", ""}},
      {"feas-rnd", {"#bcbd22", "measured (random feasible): 82 %, 0/100 full"}},
      {"edf", {"#ff7f0e", "measured: 99.99 %, 97/100 full"}},
      {"nearest", {"#2ca02c", "measured: 99.0 %, 13/100 full"}},
      {"slack", {"#9467bd", ""}},
      {"CAM", {"#1f77b4", "paper: converged J* 0.0286 (about 2.9 % missed)"}},
      {"AM", {"#d62728", "paper: converged J* 0.0933 (about 9.3 % missed)"}},
      {"CAM-pooled", {"#17becf", ""}},
      {"AM-pooled", {"#e377c2", ""}}};
  const auto it = kLooks.find(label);
  return it == kLooks.end() ? Look{"#8c564b", ""} : it->second;
}

/// A policy's line: the networks solid and thicker, the classical policies dashed.
std::string Style(const std::string& label) {
  const bool network = sim::MakeClassicalPolicy(label) == nullptr;
  return Fmt("lc rgb \"%s\" lw %d dt %d", LookOf(label).colour, network ? 2 : 1, network ? 1 : 2);
}

/// The figures' script, run from the report folder. `learning` lists (label, data file)
/// of the training logs found; `boxLabels` the box-plot columns; `scaling` the labels of
/// the index blocks of scaling.dat.
std::string GnuplotScript(const std::vector<std::pair<std::string, std::string>>& learning,
                          const std::vector<std::string>& boxLabels, const std::vector<std::string>& scaling,
                          int scenarios) {
  // Every figure starts from `init`; autoscaled axes get 5 % of headroom so that values
  // at 100 % completion stay visible.
  std::string s =
      "# The report's figures (written by mrta report). Run from this folder: gnuplot report.gp\n"
      "TERM = (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) ? \"pngcairo noenhanced font 'sans,10'\" : "
      "\"png truecolor noenhanced\"\n"
      "init = 'reset; set datafile missing \"NaN\"; set grid; set autoscale yfix; "
      "set offsets 0, 0, graph 0.05, graph 0.05'\n";
  if (!learning.empty()) {
    s += Fmt("\n# Fig. 4: learning curves\n@init\neval 'set terminal '.TERM.' size 1500,450'\nset output \"%s\"\n"
             "set multiplot layout 1,3 title \"Learning curves (validation: greedy, fixed set)\"\n"
             "set xlabel \"epoch\"\nset key below\n",
             kLearningPng);
    const char* panels[][2] = {{"2", "validation cost"}, {"3", "validation completion %"},
                               {"4", "training cost (mean over the epoch's steps)"}};
    for (const auto& [column, title] : panels) {
      s += Fmt("set ylabel \"%s\"\nplot ", title);
      for (size_t i = 0; i < learning.size(); ++i) {
        s += Fmt("%s\"%s\" using 1:%s with linespoints %s pt 7 ps 0.5 title \"%s\"", i ? ", " : "",
                 learning[i].second.c_str(), column, Style(learning[i].first).c_str(), learning[i].first.c_str());
      }
      s += "\n";
    }
    s += "unset multiplot\n";
  }

  s += Fmt("\n# Fig. 5: box plots, 200 tasks, 20 UAVs\n@init\neval 'set terminal '.TERM.' size 1500,520'\n"
           "set output \"%s\"\nset multiplot layout 1,2 title \"200 tasks, 20 UAVs, %d scenarios of the authors' "
           "test set (paper rules)\"\nset style fill solid 0.35 border -1\nset style boxplot outliers pointtype 7\n"
           "set pointsize 0.4\nset boxwidth 0.6\nunset key\nset xtics rotate by -30 (",
           kBoxPng, scenarios);
  for (size_t i = 0; i < boxLabels.size(); ++i) s += Fmt("%s\"%s\" %zu", i ? ", " : "", boxLabels[i].c_str(), i + 1);
  s += Fmt(")\nset xrange [0.3:%zu.7]\n", boxLabels.size());
  for (const auto& [file, title] : {std::pair{"box_cost.dat", "cost (lower is better)"},
                                    {"box_completion.dat", "tasks completed %"}}) {
    s += Fmt("set ylabel \"%s\"\nplot ", title);
    for (size_t i = 0; i < boxLabels.size(); ++i) {
      s += Fmt("%s\"%s\" using (%zu):%zu with boxplot lc rgb \"%s\"", i ? ", \\\n     " : "", file, i + 1, i + 1,
               LookOf(boxLabels[i]).colour);
    }
    s += "\n";
  }
  s += "unset multiplot\n";

  s += Fmt("\n# Fig. 6: against the task count, 20 UAVs, 95 %% confidence bands\n@init\n"
           "eval 'set terminal '.TERM.' size 1500,520'\nset output \"%s\"\nset multiplot layout 1,2 title "
           "\"20 UAVs, %d scenarios per task count; bands: mean +- 1.96 sd / sqrt(n)\"\n"
           "set xlabel \"tasks\"\nset xtics (50, 100, 150, 200)\nset xrange [40:210]\n"
           "set style fill transparent solid 0.15 noborder\nset key outside right\n",
           kScalingPng, scenarios);
  for (const auto& [column, title] : {std::pair{2, "mean cost"}, {5, "mean tasks completed %"}}) {
    s += Fmt("set ylabel \"%s\"\nplot ", title);
    for (size_t i = 0; i < scaling.size(); ++i) {
      const std::string style = Style(scaling[i]);
      s += Fmt("%s\"scaling.dat\" index %zu using 1:%d:%d with filledcurves %s notitle, "
               "\"\" index %zu using 1:%d with linespoints %s pt 7 title \"%s\"",
               i ? ", \\\n     " : "", i, column + 1, column + 2, style.c_str(), i, column, style.c_str(),
               scaling[i].c_str());
    }
    s += "\n";
  }
  s += "unset multiplot\n";
  return s;
}

/// Runs `gnuplot report.gp` in `dir`, its output in gnuplot.log (removed when empty).
void RunGnuplot(const std::string& gnuplot, const std::string& dir) {
  const std::string log = dir + "/gnuplot.log";
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start gnuplot: fork failed");
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || ::chdir(dir.c_str()) != 0) _exit(126);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    ::execl(gnuplot.c_str(), "gnuplot", "report.gp", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("cannot wait for gnuplot");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string first;
    try {
      const std::string text = sim::ReadWholeFile(log);
      const size_t err = text.find("line ");
      first = text.substr(err == std::string::npos ? 0 : err, 200);
      first = first.substr(0, first.find('\n'));
    } catch (const std::exception&) {
    }
    throw std::runtime_error(Fmt("gnuplot failed (%s %d)%s%s; see %s", WIFEXITED(status) ? "exit" : "signal",
                                 WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status), first.empty() ? "" : ": ",
                                 first.c_str(), log.c_str()));
  }
  if (fs::exists(log) && fs::file_size(log) == 0) fs::remove(log);
}

// [SECTION] the Markdown

std::string CostCell(const Evaluator::Result& r) {
  return r.ran ? Fmt("%.4f (%.2f %%)", r.summary.meanCost, r.summary.meanCompletionPct) : "n/a";
}

/// Builds the report section by section: each method flies what it needs (through the
/// shared Evaluator, so no setting is flown twice), writes its data files and appends
/// its Markdown. Finish() draws the figures and writes README.md last, so that its
/// presence means the report is whole.
class ReportWriter {
 public:
  ReportWriter(const ReportOptions& opt, std::vector<NetworkFile> networks)
      : m_opt(opt),
        m_networks(std::move(networks)),
        m_eval(opt),
        m_greedy(Candidates(m_networks, opt, false, 1)),
        m_all(Candidates(m_networks, opt, true, 1)) {}

  void Header();
  void Learning();
  void Headline();
  void Scaling();
  void Harder();
  void DecisionTime();
  /// Returns the number of figures drawn.
  size_t Finish(const std::string& gnuplot);

 private:
  void Write(const std::string& name, const std::string& text) const {
    sim::WriteFileAtomic(m_opt.out + "/" + name, text);
  }

  static constexpr Setting kHeadline{200, 20};
  const ReportOptions& m_opt;
  const std::vector<NetworkFile> m_networks;
  Evaluator m_eval;
  const std::vector<Candidate> m_greedy;  ///< classical and greedy networks (Figs. 5, 6)
  const std::vector<Candidate> m_all;     ///< and best-of-K (harder settings, timing)
  std::string m_md;
  // What the figures plot: (label, data file) per training log, box-plot columns,
  // index blocks of scaling.dat.
  std::vector<std::pair<std::string, std::string>> m_learning;
  std::vector<std::string> m_boxLabels, m_scalingLabels;
};

void ReportWriter::Header() {
  std::string temperatures;
  for (double t : m_opt.temperatures) temperatures += (temperatures.empty() ? "" : ",") + Fmt("%g", t);
  const std::string canonical =
      Fmt("mrta report --out %s --policies %s --scenarios %d --best %d --temperatures %s --threads %d",
          m_opt.out.c_str(), m_opt.policies.c_str(), m_opt.scenarios, m_opt.best, temperatures.c_str(), m_opt.threads);
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", &utc);
  std::string commit = CommandLine("git rev-parse --short HEAD");
  if (commit.empty()) {
    commit = "unknown (not a git checkout)";
  } else if (!CommandLine("git status --porcelain --untracked-files=no").empty()) {
    commit += " (with uncommitted changes)";
  }
  m_md += "# MRTA Studio: results\n\n";
  m_md += "Produced by `" + InvokedCommand(canonical) + "` on " + date + ", git commit " + commit + ".\n\n";

  std::string data = "the authors' test sets (their generator, numpy seed 1234), 100 scenarios each";
  if (m_opt.scenarios < kAuthorsScenarios) {
    data = Fmt("the first %d scenarios of the authors' test sets (their generator, numpy seed 1234)", m_opt.scenarios);
  } else if (m_opt.scenarios > kAuthorsScenarios) {
    data = Fmt("%d scenarios of the authors' generator with numpy seed 1234 (not the published 100)", m_opt.scenarios);
  }
  m_md += "Test data: " + data + "; paper rules; the default fleet (range 4 km, payload 10 kits, 10 km/h) with 20 " +
          Fmt("UAVs unless stated. Stochastic policies draw from the stream (seed %llu, scenario); best-of-K keeps "
              "the cheapest of K = %d sampled missions, drawn at temperature 1 unless its row names another "
              "(softmax(log p / t)).\n\n",
              static_cast<unsigned long long>(kSeed), m_opt.best);

  std::vector<std::vector<std::string>> rows;
  for (const NetworkFile& n : m_networks) {
    rows.push_back({"`" + n.role + ".bin`", n.present ? Describe(n.config) : "**missing**: left out below",
                    n.metricsPresent ? "found" : "missing"});
  }
  m_md += "Policies read from `" + m_opt.policies + "`:\n\n" + MdTable({"file", "network", "training log"}, rows, "lll");
  for (const NetworkFile& n : m_networks) {
    if (!n.present) m_md += "\nPolicy `" + n.role + ".bin` is missing; the report covers the policies found.\n";
  }
  m_md += "\n";
}

void ReportWriter::Learning() {
  m_md += "## 1. Learning curves (the paper's Fig. 4)\n\n";
  std::vector<std::vector<std::string>> rows;
  for (const NetworkFile& n : m_networks) {
    if (!n.metricsPresent) continue;
    const std::vector<EpochRow> epochs = ReadMetrics(n.metricsPath);
    if (epochs.empty()) {
      m_md += "`" + n.role + ".metrics.jsonl` holds no complete epoch yet.\n\n";
      continue;
    }
    Write("learning_" + n.role + ".dat", LearningData(epochs));
    m_learning.emplace_back(n.label, "learning_" + n.role + ".dat");
    const EpochRow* best = &epochs[0];
    double seconds = 0, replaced = 0;
    for (const EpochRow& r : epochs) {
      if (r.validationCost < best->validationCost) best = &r;
      seconds += std::isnan(r.seconds) ? 0 : r.seconds;
      replaced += std::isnan(r.replaced) ? 0 : r.replaced;
    }
    rows.push_back({n.label, Fmt("%zu", epochs.size()), Fmt("%.4f (epoch %d)", best->validationCost, best->epoch),
                    Fmt("%.3f", best->validationCompletion), Fmt("%.0f", replaced),
                    Fmt("%.1f", seconds / epochs.size() / 60.0)});
  }
  if (m_learning.empty()) {
    m_md += "No training log with a complete epoch was found, so there is no learning-curve figure.\n\n";
    return;
  }
  m_md += Fmt("![Learning curves](%s)\n\n", kLearningPng);
  m_md += MdTable({"policy", "epochs", "best validation cost", "completion % at best", "baseline replacements",
                   "minutes per epoch"},
                  rows);
  m_md += "\nValidation: greedy missions on the trainer's fixed validation set (its own training distribution: "
          "the pooled networks' mix task counts and fleet sizes, assets/policies/README.md, so their curves are not "
          "comparable with the others). "
          "Training cost: the mean over an epoch's steps of the sampled missions' cost. The paper (200 epochs "
          "logged, authors' code) reports converged greedy costs J* of 0.0286 (CAM) and 0.0933 (AM) on its "
          "baseline set, where J > 0 is the fraction of tasks missed; CAM reached AM's best cost after 7 epochs "
          "and converged in 35, AM in 73; an epoch of 10,000 instances took about 10.2 min (CAM) and 12.5-13.5 min "
          "(AM) on V100 GPUs. Costs here follow the paper rules: the missed fraction when a task is missed, "
          "-exp(-d^2) when all are completed.\n\n";
}

void ReportWriter::Headline() {
  std::vector<std::vector<double>> costs, completions;
  std::vector<std::vector<std::string>> rows;
  for (const Candidate& c : m_greedy) {
    const Evaluator::Result& r = m_eval.Get(kHeadline, c);
    if (!r.ran) continue;
    m_boxLabels.push_back(c.label);
    costs.push_back(Costs(r));
    completions.push_back(CompletionsPct(r));
    const sim::Summary& s = r.summary;
    rows.push_back({c.label, Fmt("%.4f", s.meanCost), Fmt("%.4f", s.medianCost), Fmt("%.3f", s.meanCompletionPct),
                    Fmt("%d/%d", s.fullyCompleted, s.missions), Fmt("%.2f", s.meanDistanceKm),
                    LookOf(c.label).published});
  }
  Write("box_cost.dat", Columns(m_boxLabels, costs));
  Write("box_completion.dat", Columns(m_boxLabels, completions));
  m_md += "## 2. Cost and completion at 200 tasks, 20 UAVs (the paper's Fig. 5)\n\n";
  m_md += Fmt("![Box plots of cost and completion](%s)\n\n", kBoxPng);
  m_md += MdTable({"policy", "mean cost", "median cost", "mean completion %", "fully completed", "mean distance km",
                   "published / reference"},
                  rows, "lrrrrrl");
  m_md += "\nNetworks decode greedily here. Reference figures are quoted from the project's reference notes "
          "(`shared/spec/reference-notes.md`): the paper's converged training costs, and an independent "
          "implementation of the rules measuring the classical heuristics on the 100 scenarios of this test set.\n\n";
}

/// The share of tasks a UAV flying straight from the depot at t = 0 reaches by their
/// deadline (and can fly home from): no policy completes more.
double ReachablePct(const std::vector<std::shared_ptr<const sim::Problem>>& problems) {
  double sum = 0;
  for (const auto& p : problems) {
    int reachable = 0;
    for (int k = 1; k <= p->NumTasks(); ++k) {
      reachable += p->Servable(k) && p->HomeKm(k) / p->scenario().fleet.speedKmh <= p->DeadlineH(k);
    }
    sum += 100.0 * reachable / p->NumTasks();
  }
  return problems.empty() ? NAN : sum / problems.size();
}

void ReportWriter::Scaling() {
  std::string data;
  std::vector<std::vector<std::string>> costRows, doneRows;
  for (const Candidate& c : m_greedy) {
    std::vector<std::string> costRow{c.label}, doneRow{c.label};
    std::string block = "# " + c.label + "\n# tasks mean_cost lo hi mean_completion_pct lo hi\n";
    bool any = false;
    for (int tasks : kScalingTasks) {
      const Evaluator::Result& r = m_eval.Get({tasks, 20}, c);
      if (!r.ran) {
        costRow.push_back("n/a");
        doneRow.push_back("n/a");
        continue;
      }
      any = true;
      const MeanCi cost = Ci95(Costs(r)), done = Ci95(CompletionsPct(r));
      block += Fmt("%d %s %s %s %s %s %s\n", tasks, Number(cost.mean).c_str(), Number(cost.mean - cost.half).c_str(),
                   Number(cost.mean + cost.half).c_str(), Number(done.mean).c_str(),
                   Number(done.mean - done.half).c_str(), Number(done.mean + done.half).c_str());
      costRow.push_back(Fmt("%.4f ± %.4f", cost.mean, cost.half));
      doneRow.push_back(Fmt("%.2f ± %.2f", done.mean, done.half));
    }
    costRows.push_back(costRow);
    doneRows.push_back(doneRow);
    if (!any) continue;
    // gnuplot's index blocks are separated by two blank lines.
    data += (m_scalingLabels.empty() ? "" : "\n\n") + block;
    m_scalingLabels.push_back(c.label);
  }
  Write("scaling.dat", data);
  std::vector<std::string> bound{"*upper bound: reachable in time*"};
  for (int tasks : kScalingTasks) bound.push_back(Fmt("%.2f", ReachablePct(m_eval.Problems({tasks, 20}))));
  doneRows.push_back(bound);
  std::vector<std::string> header{"policy"};
  for (int tasks : kScalingTasks) header.push_back(Fmt("%d tasks", tasks));
  m_md += "## 3. Against the number of tasks, 20 UAVs (the paper's Fig. 6)\n\n";
  m_md += Fmt("![Cost and completion against the task count](%s)\n\n", kScalingPng);
  m_md += "Mean cost ± the half-width of its 95 % confidence interval (1.96 sd / √n):\n\n" +
          MdTable(header, costRows) + "\nMean tasks completed %, same intervals:\n\n" + MdTable(header, doneRows) +
          "\nThe networks are the 200-task policies, flown greedily. The paper reports 100 % completion for CAM at "
          "50, 100 and 150 tasks, and for AM at 50 and 100. The upper bound counts the tasks a UAV flying "
          "straight from the depot at t = 0 reaches by their deadline: the others cannot be completed by any "
          "policy, so a policy at the bound completes every task that can be completed.\n\n";
}

void ReportWriter::Harder() {
  const Setting settings[] = {kHeadline, {200, 10}, {200, 5}, {500, 20}};
  std::vector<std::string> header{"policy"};
  for (const Setting& s : settings) header.push_back(Fmt("%d tasks, %d UAVs", s.tasks, s.robots));
  std::vector<std::vector<std::string>> rows(m_all.size());
  for (size_t i = 0; i < m_all.size(); ++i) rows[i].push_back(m_all[i].label);
  for (const Setting& s : settings) {
    std::fprintf(stderr, "mrta report: %d tasks, %d UAVs\n", s.tasks, s.robots);
    size_t best = m_all.size();
    for (size_t i = 0; i < m_all.size(); ++i) {
      const Evaluator::Result& r = m_eval.Get(s, m_all[i]);
      rows[i].push_back(CostCell(r));
      if (r.ran && (best == m_all.size() || r.summary.meanCost < m_eval.Get(s, m_all[best]).summary.meanCost)) best = i;
    }
    if (best < m_all.size()) rows[best].back() = "**" + rows[best].back() + "**";
  }
  rows.push_back({"*upper bound: reachable in time*"});
  for (const Setting& s : settings) rows.back().push_back(Fmt("(%.2f %%)", ReachablePct(m_eval.Problems(s))));
  m_md += "## 4. Harder settings\n\n";
  m_md += "Mean cost (mean tasks completed %); the lowest mean cost of each setting in bold. The first column "
          "repeats the headline setting for reference. n/a: a paper-context network is built for one fleet "
          "size (see the policies above) and refuses any other.\n\n" +
          MdTable(header, rows) +
          "\nReference (an independent implementation of the rules, reference notes): EDF completes 94.9 % with 10 "
          "UAVs; with 5 UAVs EDF 69.9 % and nearest 83.1 %; with 500 tasks and 20 UAVs EDF 91.9 %.\n\n";
}

void ReportWriter::DecisionTime() {
  std::fprintf(stderr, "mrta report: timing\n");
  double load[1] = {NAN};
  const bool haveLoad = getloadavg(load, 1) == 1;
  std::vector<std::shared_ptr<const sim::Problem>> timed = m_eval.Problems(kHeadline);
  timed.resize(std::min<size_t>(timed.size(), kTimedMissions));
  std::vector<std::vector<std::string>> rows;
  for (const Candidate& c : m_all) {
    if (!m_eval.Get(kHeadline, c).ran) continue;
    const Timing t = TimePolicy(*c.policy, timed);
    rows.push_back({c.label, Fmt("%.2f", t.decisionUs), Fmt("%.3f", t.beginMs), Fmt("%.3f", t.missionMs),
                    Fmt("%.1f", t.decisions)});
  }
  const std::string cpu = CommandLine("grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'");
  m_md += "## 5. Decision time\n\n";
  m_md += Fmt("Single thread, 200 tasks and 20 UAVs, medians over %zu missions, on this machine: %u cores%s%s. ",
              timed.size(), std::max(1u, std::thread::hardware_concurrency()), cpu.empty() ? "" : ", ", cpu.c_str());
  if (haveLoad) {
    m_md += Fmt("The 1-minute load average was %.2f when timing started (other work slows these figures). ", load[0]);
  }
  m_md += "Per decision: one call to the policy; setup: once per mission (a network encodes the scenario; best-of-K "
          "flies its K samples there, on one thread); mission: all of it, the simulator's steps included.\n\n" +
          MdTable({"policy", "per decision µs", "setup ms", "per mission ms", "decisions"}, rows) +
          "\nThe paper reports 2.3-2.4 ms per robot decision on its GPUs.\n\n";
}

size_t ReportWriter::Finish(const std::string& gnuplot) {
  Write("results.csv", m_eval.Csv());
  Write("report.gp", GnuplotScript(m_learning, m_boxLabels, m_scalingLabels, m_opt.scenarios));
  RunGnuplot(gnuplot, m_opt.out);
  std::vector<std::string> pngs{kBoxPng, kScalingPng};
  if (!m_learning.empty()) pngs.push_back(kLearningPng);
  for (const std::string& png : pngs) {
    const std::string path = m_opt.out + "/" + png;
    if (!fs::is_regular_file(path) || fs::file_size(path) == 0) throw std::runtime_error("gnuplot did not write " + path);
  }
  m_md += "## Files\n\n`results.csv` (every mission flown), `box_cost.dat`, `box_completion.dat`, `scaling.dat`, "
          "`learning_*.dat` and `report.gp` (run `gnuplot report.gp` here to redraw the figures).\n";
  Write("README.md", m_md);
  return pngs.size();
}

}  // namespace

void RegisterReport(CLI::App& app) {
  auto opt = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand("report", "Regenerate the results report (Markdown + gnuplot figures)");
  cmd->add_option("--out,-o", opt->out, "report folder to write (README.md, figures, data, report.gp)")->required();
  std::string files;
  for (const app::ShippedPolicy& shipped : app::kShippedPolicies) files += std::string(shipped.role) + ".bin, ";
  cmd->add_option("--policies", opt->policies, "folder with " + files + "and their .metrics.jsonl")
      ->capture_default_str();
  cmd->add_option("--scenarios,-n", opt->scenarios, "scenarios per setting (100 = the authors' whole test sets)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--best,-k", opt->best, "K of best-of-K sampling")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--temperatures", opt->temperatures, "sampling temperatures of best-of-K (a row each)")
      ->delimiter(',')
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--threads,-j", opt->threads, "worker threads (0 = all cores; timing is single-thread)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->callback([opt]() {
    const auto start = Clock::now();
    // Fail before any long evaluation when the figures cannot be drawn.
    const std::string gnuplot = FindOnPath("gnuplot");
    if (gnuplot.empty()) {
      throw std::runtime_error("mrta report needs gnuplot, which is not on PATH (Debian package gnuplot-nox)");
    }
    ReportWriter report(*opt, FindNetworks(opt->policies));
    fs::create_directories(opt->out);
    report.Header();
    report.Learning();
    report.Headline();
    report.Scaling();
    report.Harder();
    report.DecisionTime();
    const size_t figures = report.Finish(gnuplot);
    std::fprintf(stderr, "mrta report: wrote %s/README.md and %zu figures in %.0f s\n", opt->out.c_str(), figures,
                 std::chrono::duration<double>(Clock::now() - start).count());
  });
}

}  // namespace mrta::cli
