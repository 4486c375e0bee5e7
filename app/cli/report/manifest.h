// MANIFEST.json: what each shipped weight file is, written by `mrta report` next to the
// policies it read (assets/policies/MANIFEST.json) and checked against the files by
// tests/cli/test_manifest.cpp. Per file (app::kShippedPolicies): its size and SHA-256,
// its model configuration and parameter counts (from the file), its provenance (recipe,
// stage, epoch, note), its validation figures at that epoch (from NAME.metrics.jsonl) and
// its greedy results on the authors' test sets (the numbers of the report's results.csv).
//
// Provenance cannot be derived from the files: it is kept in the existing manifest, by
// hand, and every regeneration preserves it while it rewrites every other field.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cli/report/evaluate.h"
#include "cli/report/options.h"

namespace mrta::cli::report {

/// The manifest's name, in the policies folder.
constexpr const char* kManifestName = "MANIFEST.json";

/// The hex SHA-256 of a file's bytes (OpenSSL's EVP API). Throws std::runtime_error if the
/// file cannot be read.
std::string Sha256File(const std::string& path);

/// Where a shipped file comes from: the part of an entry the report keeps as it finds it.
struct Provenance {
  std::string recipe;  ///< relative to the policies folder, e.g. "recipes/cam.recipe"
  std::string stage;   ///< the recipe's stage ("" = not known yet; null in the file)
  int epoch = -1;      ///< the epoch of that stage's run the file is (-1 = not known; null)
  std::string note;    ///< free text, e.g. when the file predates its recipe
};

/// The provenance of each file of a manifest ("cam.bin" -> ...); empty if `path` does not
/// exist. Throws std::runtime_error naming the file and the problem if it is not a
/// manifest: bad JSON, an entry without "file", a file that is not shipped, a provenance
/// with an unknown or mistyped field (so that nothing written by hand is dropped).
std::map<std::string, Provenance> ReadProvenance(const std::string& path);

/// The manifest of one report: prepared (and checked) before the evaluation, written
/// after it.
class Manifest {
 public:
  /// Reads the provenance of `path` (ReadProvenance) and completes it for the policies in
  /// opt.policies: a shipped file without an entry gets recipes/ROLE.recipe and an unknown
  /// epoch (said on stderr); a present recipe must parse and hold the stage (an unknown
  /// stage becomes its last, whose policy the recipe ships); a known epoch must be in the
  /// file's training log. Throws std::runtime_error on any of these, before hours are
  /// spent flying.
  static Manifest Prepare(const std::string& path, const ReportOptions& opt, const std::vector<NetworkFile>& networks);

  /// Writes the manifest (atomically): every field regenerated from the files and from
  /// `eval`'s greedy results of `greedy` (the networks among them) on ReportSettings(),
  /// each entry's provenance as prepared.
  void Write(Evaluator& eval, const std::vector<Candidate>& greedy) const;

  const std::string& path() const { return m_path; }

 private:
  std::string m_path;
  const ReportOptions* m_opt = nullptr;
  std::vector<NetworkFile> m_networks;
  std::map<std::string, Provenance> m_provenance;  ///< by file name ("cam.bin")
};

}  // namespace mrta::cli::report
