// Share links: a whole mission (scenario, rule set, policy, playback time, map view) in
// the fragment of a URL, "index.html#v1.<base64url>", so that no server ever sees it.
// The format is docs/share-links.md. Standard C++ and mrta::sim only, so that the web
// page (em++) reads and writes the same links as `mrta share` and the desktop studio.
//
// A link holds only data. Its policy is a name from a fixed list (a shipped network or a
// classical policy), never a file or a URL: nothing in a link makes a page fetch anything.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mrta/sim/generators.h"
#include "mrta/sim/scenario.h"

namespace mrta::share {

/// The format version this library writes, and the only one it reads.
constexpr int kFormatVersion = 1;

/// The grid of a quantized scenario, P bits: positions (depot, tasks) q in 0 ... 2^P - 1
/// along each axis, x = widthKm * q / (2^P - 1) (0 and the edge are on it); deadlines whole
/// multiples of 2^-(P+4) h. P = 16: 15 mm steps on a 1 km side and 3.4 ms, about the time
/// a UAV at 10 km/h needs for one step. Every link says its own P.
constexpr int kDefaultGridBits = 16;
constexpr int kMinGridBits = 12;
constexpr int kMaxGridBits = 26;
/// The grid of the view's centre (any P): 65535 steps a side, as positions at P = 16.
constexpr int kViewGridSteps = 65535;
/// The playback time (any P): whole multiples of 2^-20 h.
constexpr double kPlaybackStepH = 1.0 / 1048576.0;

/// A grid of P bits (kMinGridBits ... kMaxGridBits).
struct Grid {
  int bits = kDefaultGridBits;
  double Steps() const { return static_cast<double>((1u << bits) - 1); }  ///< 2^P - 1
  double DeadlineStepH() const { return 1.0 / static_cast<double>(1ull << (bits + 4)); }
};
/// Longest scenario name a link keeps (bytes; a longer one is cut at a UTF-8 boundary).
constexpr int kMaxNameBytes = 64;
/// A generator reference is used, and accepted, only if regenerating it draws at most
/// this many tasks (scenarios up to and including the index, or the authors' whole set).
constexpr int64_t kMaxGeneratedTasks = 1000000;

/// The policy a link names.
struct SharedPolicy {
  /// A shipped network ("cam", "am", "cam-pooled", "am-pooled", "cam-live": assets/policies/NAME.bin)
  /// or a classical policy (sim::ClassicalPolicyNames()); "" = none, the opener chooses.
  std::string name;
  enum class Decode { kGreedy, kSample, kBestOf };
  Decode decode = Decode::kGreedy;  ///< networks only
  int samples = 16;                 ///< kBestOf: K sampled missions, the cheapest is flown
  double temperature = 1.0;         ///< kSample, kBestOf: softmax temperature (> 0)
  /// Networks: the weight file's own action set, or an override (",actions=rules|timely").
  enum class Actions { kFile, kRules, kTimely };
  Actions actions = Actions::kFile;
  /// Networks: WeightsFingerprint() of the file the link was made with (0 = not recorded),
  /// so an opener can tell that its shipped file differs.
  uint32_t weightsFingerprint = 0;

  /// A shipped network (as opposed to a classical policy or none).
  bool IsNetwork() const;
};

/// The map's view: the km point at the centre of the map's free part, and the zoom
/// relative to the view that fits the area (1 = fitted, 2 = twice as close).
struct SharedView {
  double centerXKm = 0.5;
  double centerYKm = 0.5;
  double zoom = 1.0;
};

/// Everything a link holds.
struct SharedMission {
  sim::Scenario scenario;
  sim::RuleSet rules = sim::RuleSet::kPaper;
  SharedPolicy policy;
  uint64_t seed = 1;                ///< the mission's random stream (mrta eval --seed; the studio flies 1)
  std::optional<double> timeH;      ///< playback time, paused there; none = play from the start
  std::optional<SharedView> view;   ///< none = fit the area
  /// The grid of a quantized scenario (encoding: the one to use; decoding: the link's,
  /// kDefaultGridBits for a generator reference). Finer grids give longer links.
  Grid grid;
  /// Encoding: how many scenarios the set `scenario` came from holds (the authors
  /// generator's scenarios depend on it; 0 = unknown: 100, the authors' test sets, and
  /// index + 1 are tried). Decoding: that count for an authors generator reference, else 0.
  int datasetSize = 0;
};

/// How a link holds its scenario: a generator reference (exact) or quantized values.
enum class ScenarioForm { kGenerated, kQuantized };

/// "#v1." followed by the base64url of the mission (append it to the page's address).
/// The scenario is a generator reference if GeneratedFrom() finds one, else quantized
/// (docs/share-links.md#quantized-scenarios): EncodeShareLink(DecodeShareLink(x)) == x.
/// Throws std::invalid_argument ("share link: ...") for an invalid scenario (sim::Validate),
/// policy or grid, a deadline of 2^(49-P) h or more, a playback time < 0, a zoom <= 0.
std::string EncodeShareLink(const SharedMission& mission);

/// Decodes a whole link ("https://host/index.html#v1.…"), a fragment ("#v1.…") or the
/// bare "v1.…" (surrounding white space ignored). The scenario is the link's: regenerated
/// exactly, or the grid values. Throws std::invalid_argument with a one-line message for
/// an empty, foreign, newer ("made by a newer MRTA Studio (format v3; this one reads v1)"),
/// truncated or corrupted link, an unknown policy or an invalid scenario.
SharedMission DecodeShareLink(const std::string& linkOrFragment);

/// The form EncodeShareLink() gives `mission`'s scenario.
ScenarioForm FormOf(const SharedMission& mission);

/// The generator run that produced `scenario` unedited: its name parses
/// (sim::ParseGeneratedName) and sim::Generate() gives it again, every field equal, within
/// kMaxGeneratedTasks. `datasetSize` as SharedMission::datasetSize. On success fills
/// `spec` (count = what to generate) and `index`.
bool GeneratedFrom(const sim::Scenario& scenario, int datasetSize, sim::GeneratorSpec* spec, int* index);

/// The policy of a spec as `mrta` and the studio write them: a classical name ("slack"),
/// or "cam:PATH" / "am:PATH" whose file is a shipped network by its base name
/// (".../cam-pooled.bin"), with ",greedy", ",sample", ",best=K", ",t=T",
/// ",actions=rules|timely" (",threads=N" is dropped: it changes no decision). The
/// fingerprint is left 0. Throws std::invalid_argument naming the problem (another weight
/// file, a model kind that does not match, an unknown policy or option).
SharedPolicy SharedPolicyFromSpec(const std::string& spec);

/// The spec that flies `policy` with the weight files of `policiesDir`: a classical name
/// as is, "cam:DIR/cam-pooled.bin,t=0.5,best=16" for a network (",t=1" left out, ",best=K"
/// last, as the studio's policy list expects); "" for none.
std::string PolicySpec(const SharedPolicy& policy, const std::string& policiesDir);

/// The weight file of a network spec ("cam:PATH,best=8" -> PATH); "" for a classical one.
std::string WeightFileOf(const std::string& spec);

/// The names a link may give: the shipped networks, then the classical policies.
std::vector<std::string> ShareablePolicyNames();

/// FNV-1a (32-bit) of a weight file's bytes, never 0: the fingerprint a link records.
uint32_t WeightsFingerprint(const std::string& fileBytes);

/// WeightsFingerprint() of the weight file at `path`, read as every weight file is
/// (sim::ReadWholeFile: a regular file of at most sim::kMaxWeightFileBytes, never a FIFO or
/// a device). Throws std::runtime_error with one line naming the path.
uint32_t WeightFileFingerprint(const std::string& path);

}  // namespace mrta::share
