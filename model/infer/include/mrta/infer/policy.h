// Network policies for the simulator's policy interface: greedy, sampling with a
// temperature, and best-of-K sampling.
#pragma once

#include <memory>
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

/// Parses a policy spec "cam:FILE" or "am:FILE" with optional ",sample", ",best=K",
/// ",t=T", ",threads=N", ",actions=timely" (e.g. "cam:assets/policies/cam.bin,best=32,t=1.5"),
/// or a search: ",search=1s" (CPU seconds per mission) or ",search=K" (rollouts), with
/// ",sym=S", ",starts=M", ",improve=none|branch|sample|beam", ",beam=WxE" (SearchOptions);
/// nullptr if the spec does not start with "cam:" or "am:". Throws std::invalid_argument for a bad
/// option and WeightError for a bad file or a file of the other model kind.
std::unique_ptr<sim::Policy> MakeNetworkPolicyFromSpec(const std::string& spec);

/// A search over a classical policy: "slack,search=1s" (the search options as above);
/// nullptr if the spec is not a classical name with options.
std::unique_ptr<sim::Policy> MakeClassicalSearchFromSpec(const std::string& spec);

/// A search policy: at Begin() it searches the mission with `guide` (search.h) and then
/// flies the best plan found. A dynamic mission is flown greedily by the guide instead
/// (a search would see tasks before their release).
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

}  // namespace mrta::infer
