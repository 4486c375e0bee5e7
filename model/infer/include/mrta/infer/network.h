// The inference half of the networks (Eigen; no LibTorch; builds with em++). Eigen stays
// out of this header. A Network is immutable once built and may be shared by threads;
// an Encoding is one mission's precomputation and belongs to one thread.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mrta/infer/features.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/mission.h"

namespace mrta::infer {

class Network;

/// Per-mission state: node embeddings, the decoder's precomputed keys, values and
/// fixed query, and scratch space for decisions. Reusable across missions.
class Encoding {
 public:
  Encoding();
  ~Encoding();
  Encoding(Encoding&&) noexcept;
  Encoding& operator=(Encoding&&) noexcept;
  /// The encoder's node embeddings, row-major (N + 1) x D (node 0 = depot).
  std::vector<float> NodeEmbeddings() const;
  /// The nodes the last Network::LogProbs() let the policy choose (its config's
  /// actions): the ones with a finite log-probability. Valid until the mission's next Step().
  const ActionSet& Actions() const;
  /// `rivals`, `last` and `cover` decoders: the rival flags (RivalFeatures, NumNodes() entries) of
  /// the last LogProbs(); nullptr for other decoders.
  const float* Rivals() const;
  /// `last` and `cover` decoders: the last-chance flags (LastChanceFeatures) of the last
  /// LogProbs(); nullptr for other decoders.
  const float* LastChance() const;
  /// `cover` decoders: the cover fractions (CoverFeatures) of the last LogProbs(); nullptr
  /// for other decoders.
  const float* Cover() const;

 private:
  friend class Network;
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

class Network {
 public:
  /// Builds the network from validated weights; throws WeightError if they do not
  /// describe a complete network of their config.
  explicit Network(WeightFile weights);
  ~Network();
  /// Reads and builds; throws WeightError naming the file.
  static std::shared_ptr<const Network> Load(const std::string& path);

  const ModelConfig& config() const;
  const WeightFile& weights() const;

  /// Encodes a problem: once per mission, before its first decision. For a dynamic
  /// mission only the tasks known at the start; LogProbs encodes the known tasks again
  /// whenever the mission's KnownVersion() changes (the encoder never sees an unknown task).
  void Encode(const sim::Problem& problem, Encoding* encoding) const;
  /// Encode in steps, for callers that spread long work over time (the web page's
  /// frames): BeginEncode, then EncodeStep until it returns true; the encoding is then
  /// Encode's, bit for bit (Encode is these two in a loop). A step is one piece of the
  /// encoder: the input embedding (the CAM's whole encoder, O(N)), then per attention
  /// layer its Q, K, V, each head (O(N^2 D / H)), W_o with FF1, and FF2, then the
  /// decoder's precomputation; in the web build each of these a block of 128 rows (the
  /// same numbers: a row's sums do not depend on the block). `problem` must outlive the
  /// steps; LogProbs throws std::logic_error on an encoding still under way.
  void BeginEncode(const sim::Problem& problem, Encoding* encoding) const;
  bool EncodeStep(Encoding* encoding) const;
  /// As Encode, with node embeddings computed elsewhere (row-major (N + 1) x D): the
  /// trainer encodes a batch in LibTorch (batch normalisation in training mode) and
  /// decodes here, so that rollouts sample from the distribution it differentiates.
  /// Static problems only (std::invalid_argument for a dynamic one).
  void EncodeFrom(const sim::Problem& problem, const float* embeddings, Encoding* encoding) const;
  /// Log-probabilities over nodes 0..N of the decision `mission` is at (its Robot() at
  /// NowH()); -infinity for the nodes it may not choose (encoding->Actions()). `encoding` must come from Encode() of the
  /// mission's problem. Throws std::invalid_argument for a `paper` policy flown by a
  /// fleet of another size.
  void LogProbs(const sim::Mission& mission, Encoding* encoding, std::vector<float>* logProbs) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mrta::infer
