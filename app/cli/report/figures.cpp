// The figures of `mrta report` (figures.h).
#include "cli/report/figures.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "cli/report/text.h"
#include "mrta/sim/files.h"
#include "mrta/sim/policy.h"

namespace mrta::cli::report {

namespace fs = std::filesystem;

// [SECTION] training logs

std::vector<LearningEpoch> ReadLearning(const std::string& path) {
  // Per epoch: the sum and count of its steps' costs, and its (last) epoch line.
  std::map<int, std::pair<double, int>> stepCost;
  std::map<int, train::EpochMetrics> epochs;
  for (const train::Metric& m : train::ReadMetricsFile(path)) {
    if (m.IsStep() && std::isfinite(m.step.cost)) {
      auto& [sum, count] = stepCost[m.step.epoch];
      sum += m.step.cost;
      ++count;
    } else if (m.IsEpoch()) {
      epochs[m.epoch.epoch] = m.epoch;
    }
  }
  std::vector<LearningEpoch> out;
  for (const auto& [epoch, metrics] : epochs) {
    LearningEpoch e;
    e.metrics = metrics;
    const auto it = stepCost.find(epoch);
    if (it != stepCost.end()) e.meanStepCost = it->second.first / it->second.second;
    out.push_back(e);
  }
  return out;
}

// [SECTION] data files

std::string LearningData(const std::vector<LearningEpoch>& rows) {
  std::string out = "# epoch validation_cost validation_completion_pct mean_step_cost candidate_cost baseline_cost "
                    "baseline_replaced epoch_s\n";
  for (const LearningEpoch& r : rows) {
    const train::EpochMetrics& e = r.metrics;
    out += Fmt("%d", e.epoch);
    for (double v : {e.validationCost, e.validationCompletion, r.meanStepCost, e.candidateCost, e.baselineCost,
                     e.baselineReplaced ? 1.0 : 0.0, e.Seconds()}) {
      out += " " + Number(v);
    }
    out += "\n";
  }
  return out;
}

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

namespace {

/// A policy's line: the networks solid and thicker, the classical policies dashed.
std::string Style(const std::string& label) {
  const bool network = sim::MakeClassicalPolicy(label) == nullptr;
  return Fmt("lc rgb \"%s\" lw %d dt %d", LookOf(label).colour, network ? 2 : 1, network ? 1 : 2);
}

}  // namespace

// [SECTION] the gnuplot script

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

}  // namespace mrta::cli::report
