// The architecture of a policy network, shared by the LibTorch (training) and Eigen
// (inference) halves and stored in every weight file. docs/model.md describes the
// networks, the features and their normalisation.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mrta::infer {

/// Which encoder: the paper's covariant k-nearest-neighbour encoder, or Kool's attention model.
enum class ModelKind { kCam, kAm };
/// Which decoder context: the paper's seven features for a fixed fleet size, or ours,
/// pooled over the other robots so that one policy flies any fleet size.
enum class ContextKind { kPaper, kPooled };
/// Which nodes the policy may choose: every node the rules allow, or (`timely`) only the
/// tasks it reaches before their deadline. A late visit completes nothing and only burns
/// range and time, so `timely` drops it unless nothing else is allowed (then the rules'
/// set is kept). docs/model.md has the details.
enum class ActionKind { kRules, kTimely };
/// Dynamic node features of the decoder: none (the paper's), or (`slack`) at every
/// decision each node's distance from the deciding robot and its slack (deadline - now -
/// travel time), added to the glimpse and logit keys through learned D x F maps
/// (tensors dec.dyn_glimpse, dec.dyn_logit); `rivals` adds a third feature, 1 where
/// another robot would reach the task sooner and in time (RivalFeatures in features.h);
/// `last` adds a fourth, 1 where the deciding robot reaches the task in time and no other
/// robot can at all, so that the deciding robot is its last chance (LastChanceFeatures);
/// `cover` adds a fifth, graded: 1 / (1 + the other robots that can reach the task in
/// time), where the deciding robot can (CoverFeatures), which also tells the decoder how
/// large the fleet is around each task. docs/model.md has the details.
enum class DynamicKind { kNone, kSlack, kRivals, kLast, kCover };
/// A code of the fleet size for the decoder's query (`pooled` contexts only): none (the
/// context's others / 20 only, which enters the query linearly, so that the policy can
/// change with the fleet size only monotonically), or (`hat`) kFleetCodes hat functions
/// of R, added to the query through a learned D x kFleetCodes map (tensor dec.fleet): a
/// piecewise-linear function of R, so that a behaviour can belong to a band of fleet
/// sizes (FleetHats in features.h).
enum class FleetCode { kNone, kHat };

const char* ModelKindName(ModelKind kind);      ///< "cam" / "am"
const char* ContextKindName(ContextKind kind);  ///< "paper" / "pooled"
const char* ActionKindName(ActionKind kind);    ///< "rules" / "timely"
const char* DynamicKindName(DynamicKind kind);  ///< "none" / "slack" / "rivals" / "last" / "cover"
const char* FleetCodeName(FleetCode code);      ///< "none" / "hat"
bool ParseFleetCode(const std::string& text, FleetCode* out);
bool ParseModelKind(const std::string& text, ModelKind* out);
bool ParseContextKind(const std::string& text, ContextKind* out);
bool ParseActionKind(const std::string& text, ActionKind* out);
bool ParseDynamicKind(const std::string& text, DynamicKind* out);

/// Per-robot features of the `pooled` context (see features.h).
constexpr int kOtherFeatures = 5;
/// Numeric features of the deciding robot: time, range fraction, payload fraction.
constexpr int kOwnFeatures = 3;
/// The dynamic node features a decoder has, by name. Each DynamicKind has every feature
/// of the narrower ones, and each feature has fixed columns in the dec.dyn_* maps
/// (distance / s and slack / tau in 0 and 1, then the rival flag, the last-chance flag and
/// the cover fraction), so the F = Columns() leading columns of that order are used.
struct DynamicFeatureSet {
  bool slack = false;       ///< distance and slack (columns 0, 1; every dynamic kind)
  bool rival = false;       ///< column 2
  bool lastChance = false;  ///< column 3
  bool cover = false;       ///< column 4
  bool Any() const { return slack; }
  /// The width F of the dec.dyn_* maps.
  int Columns() const { return slack ? 2 + rival + lastChance + cover : 0; }
};
/// The features of a kind: none; slack; slack and rival; ... and last chance; ... and cover.
DynamicFeatureSet FeaturesOf(DynamicKind kind);
/// The most of any kind.
constexpr int kMaxDynamicFeatures = 5;
/// Hat functions of the `hat` fleet code: centred on 5, 10, ..., 30 robots, 5 wide.
constexpr int kFleetCodes = 6;

/// Everything that fixes the shapes of the network. "Def + Default" style: a default
/// constructed config is the paper's CAM.
struct ModelConfig {
  ModelKind kind = ModelKind::kCam;
  ContextKind context = ContextKind::kPaper;
  int embed = 128;      ///< embedding size D
  int heads = 8;        ///< decoder glimpse heads (and AM encoder heads); D % heads == 0
  int neighbours = 5;   ///< CAM: k nearest other tasks
  int layers = 3;       ///< AM: attention layers
  int feedForward = 512;///< AM: feed-forward hidden size
  int robots = 20;      ///< `paper` context: the fleet size it is built for (0 for `pooled`)
  double tanhClip = 10.0;
  ActionKind actions = ActionKind::kRules;  ///< no tensors; optional in weight files (default rules)
  DynamicKind dynamic = DynamicKind::kNone; ///< optional in weight files (default none)
  FleetCode fleet = FleetCode::kNone;       ///< optional in weight files (default none); `pooled` only

  /// Size of the decoder context vector.
  int ContextSize() const;
  /// "" if consistent, else what is wrong (e.g. "embed 100 is not a multiple of heads 8").
  std::string Check() const;
  /// key=value lines, as stored in weight files.
  std::string ToText() const;
  /// Parses ToText() output; unknown keys, bad values and inconsistencies are errors
  /// (returned as "" on success, else the problem).
  std::string FromText(const std::string& text);
};

/// One named tensor of the architecture: name and shape, in storage order.
struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
  std::string block;  ///< "encoder", "decoder" or "context", for `mrta info`
};

/// Every tensor a network with this config has, in a fixed order. Linear layers store
/// weight [out, in] and bias [out], as torch::nn::Linear; batch normalisation stores
/// weight, bias, running_mean and running_var.
std::vector<TensorSpec> ArchitectureTensors(const ModelConfig& config);

}  // namespace mrta::infer
