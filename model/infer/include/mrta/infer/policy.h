// Network policies for the simulator's policy interface: greedy, sampling with a
// temperature, and best-of-K sampling.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mrta/infer/network.h"
#include "mrta/infer/search.h"
#include "mrta/sim/policy.h"

namespace mrta::infer {

/// How a network policy turns log-probabilities into a decision.
struct DecodeOptions {
  enum class Mode { kGreedy, kSample, kBestOf, kSearch };
  Mode mode = Mode::kGreedy;
  double temperature = 1.0;  ///< kSample / kBestOf: softmax temperature (kSearch: search.temperature)
  int samples = 16;          ///< kBestOf: K sampled missions, the cheapest is flown
  int threads = 0;           ///< kBestOf: worker threads (0 = all cores)
  SearchOptions search;      ///< kSearch: the search flown at Begin() (search.h), one thread
};

/// The decision rule of network policies: the most probable feasible node (greedy,
/// ties to the lowest index) or a draw from softmax(log p / T) over the feasible nodes.
int SelectNode(const std::vector<float>& logProbs, const sim::NodeSpan& feasible, const DecodeOptions& options,
               sim::Rng& rng);

/// A policy flying `network`. Greedy takes the most probable node (ties to the lowest
/// index); sampling draws from softmax(log p / T) with the mission's random stream;
/// best-of-K flies K sampled missions at Begin() (in parallel, each with its own stream
/// derived from the mission's), keeps the one with the lowest cost and replays it.
std::unique_ptr<sim::Policy> MakeNetworkPolicy(std::shared_ptr<const Network> network, DecodeOptions options,
                                               std::string name);

/// A network policy spec, parsed: "cam:FILE" or "am:FILE" with optional ",greedy",
/// ",sample", ",best=K" (K in 1..100000), ",t=T" (T > 0), ",threads=N" (0..1024),
/// ",actions=rules|timely" (e.g. "cam:assets/policies/cam.bin,best=32,t=1.5"), or a
/// search: ",search=1s" (CPU seconds) or ",search=K" (rollouts) per plan: one plan for a
/// static mission, one more at each release or loss of a dynamic one; with
/// ",sym=S", ",starts=M", ",improve=none|branch|sample|beam", ",beam=WxE" (SearchOptions).
struct NetworkSpec {
  ModelKind kind = ModelKind::kCam;
  std::string path;                   ///< the weight file (not read by the parser)
  DecodeOptions decode;
  std::optional<ActionKind> actions;  ///< overrides the file's action set

  /// The spec as text, options in a fixed order ("am:F,best=8,t=1.5"); parses back equal.
  std::string ToText() const;
};

/// The one parser of network policy specs (the CLI, the studio, recipes' teachers).
/// nullopt if `spec` does not start with "cam:" or "am:"; throws std::invalid_argument
/// naming the spec and the bad option. Reads no file.
std::optional<NetworkSpec> ParseNetworkSpec(const std::string& spec);

/// The network of a parsed spec: reads its weight file (with the spec's action set, if
/// it overrides the file's). Throws WeightError for a bad file or one of the other kind.
std::shared_ptr<const Network> ReadNetwork(const NetworkSpec& spec);
/// ReadNetwork's second half, for callers that read the file in a step of their own:
/// the network of `spec` built from its file's `weights` (WeightFile::Read of spec.path).
std::shared_ptr<const Network> BuildNetwork(const NetworkSpec& spec, WeightFile weights);

/// A policy from a parsed spec: reads the weight file. Throws WeightError for a bad file
/// or a file of the other model kind. `name` is the policy's Name() ("" = spec.ToText()).
std::unique_ptr<sim::Policy> MakeNetworkPolicy(const NetworkSpec& spec, const std::string& name = "");

/// ParseNetworkSpec then MakeNetworkPolicy (named `spec` as given); nullptr if the spec
/// does not start with "cam:" or "am:".
std::unique_ptr<sim::Policy> MakeNetworkPolicyFromSpec(const std::string& spec);

/// A search over a classical policy: "slack,search=1s" (the search options as above);
/// nullptr if the spec is not a classical name with options.
std::unique_ptr<sim::Policy> MakeClassicalSearchFromSpec(const std::string& spec);

/// A search policy: at Begin() it searches the mission with `guide` (search.h) and then
/// flies the best plan found. On a dynamic mission it searches the known part of the
/// mission only (sim::RestrictToKnown) and searches again from the current state at every
/// decision after a release or a loss, each plan with the whole budget
/// (docs/search.md#dynamic-missions).
std::unique_ptr<sim::Policy> MakeSearchPolicy(const Guide& guide, SearchOptions options, std::string name);

/// The guide and search options of a search spec ("cam:FILE,search=1s", "slack,search=64"),
/// for callers that run the search themselves (the studio's Improve plan, eval's budget
/// sweep). Throws as MakeNetworkPolicyFromSpec; std::invalid_argument if it is no search.
struct SearchSpec {
  std::unique_ptr<Guide> guide;
  SearchOptions options;
};
SearchSpec ParseSearchSpec(const std::string& spec);

/// Help text for the spec syntax.
std::string NetworkPolicyHelp();

/// About how many bytes encoding a mission of `tasks` tasks takes at its peak: for the AM
/// its attention's two (N + 1) x (N + 1) float matrices (one layer and head at a time) and
/// the activations, for the CAM the activations and neighbourhoods (O(N)).
double EncoderMemoryBytes(const ModelConfig& config, int tasks);

/// "" if EncoderMemoryBytes fits in this machine's physical memory, else a one-line
/// explanation of what is needed and why. Network policies check it before encoding
/// (std::runtime_error), so that a mission too large says so instead of std::bad_alloc.
std::string EncoderMemoryProblem(const ModelConfig& config, int tasks);

}  // namespace mrta::infer
