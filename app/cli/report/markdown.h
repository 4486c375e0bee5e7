// The Markdown of `mrta report`: README.md, section by section, with the data files and
// figures each section plots.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "cli/report/evaluate.h"
#include "cli/report/options.h"

namespace mrta::cli::report {

/// Builds the report section by section: each method flies what it needs (through the
/// shared Evaluator, so no setting is flown twice), writes its data files and appends
/// its Markdown. Finish() draws the figures and writes README.md last, so that its
/// presence means the report is whole. `opt` must outlive the writer.
class ReportWriter {
 public:
  ReportWriter(const ReportOptions& opt, std::vector<NetworkFile> networks);

  void Header();
  void Learning();
  void Headline();
  void Scaling();
  void Harder();
  /// Live missions: dynamic flood sets, each policy against its clairvoyant self (live.cpp).
  void Live();
  void DecisionTime();
  /// Section 6 (search_section.cpp): completion against the CPU budget per mission for
  /// greedy, best-of-K and the search, 200 tasks and 5 UAVs.
  void Search();
  /// Returns the number of figures drawn.
  size_t Finish(const std::string& gnuplot);

  /// The networks found, the greedy candidates and their results (for the manifest).
  const std::vector<NetworkFile>& networks() const { return m_networks; }
  const std::vector<Candidate>& greedy() const { return m_greedy; }
  Evaluator& evaluator() { return m_eval; }

 private:
  void Write(const std::string& name, const std::string& text) const;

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
  std::string m_budgetScript;  // Search()'s part of report.gp ("" = no figure)
};

}  // namespace mrta::cli::report
