// An Encoding's state for network_kernels.cpp (native and web builds), after its kernel,
// column and layer headers: the encoder's output, its keys, and a decision's buffers.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Dense>

#include "mrta/infer/features.h"
#include "network_kernels.h"

namespace mrta::infer::MRTA_ISA_NAMESPACE {
namespace {

/// Nodes per SIMD block of the decision kernels (a multiple of every vector width).
constexpr int kBlock = 32;
/// n rounded up to whole blocks.
int RoundUp(int n) { return (n + kBlock - 1) / kBlock * kBlock; }

/// A decision's buffers: aligned as Eigen's own vectors, so that its vectorised passes
/// over them (exp, tanh, the sums of arrays) treat every element alike on every
/// allocation. Over std::vector's 16-byte alignment they peeled a varying head off to
/// scalar code, and a policy's log-probabilities changed in the last bits from one
/// mission to the next.
using Floats = std::vector<float, Eigen::aligned_allocator<float>>;

/// An Encoding's state (network_kernels.h).
class EncodingState final : public EncodingCore {
 public:
  std::vector<float> NodeEmbeddings() const override { return std::vector<float>(h.data(), h.data() + h.size()); }
  const ActionSet& Actions() const override { return actions; }
  const float* Rivals() const override { return rival.empty() ? nullptr : rival.data(); }
  const float* LastChance() const override { return last.empty() ? nullptr : last.data(); }
  const float* Cover() const override { return cover.empty() ? nullptr : cover.data(); }

  EncoderRun run;        // an encoding under way (kDone once made)
  Mat h;                 // node embeddings (N + 1) x D
  // Glimpse and logit keys feature-major: column d holds every node's value, padded to
  // `stride` (a multiple of kBlock) nodes, so a decision runs along the nodes in SIMD
  // blocks with no horizontal sums. Values node-major: (N + 1) x D.
  int nodes = 0, stride = 0;
  Floats keys, logitKeys;  // D x stride
  Mat values;
  Mat ctxRows;           // (N + 1) x D: h W_ctx[h-part]^T, a row per node
  Vec fixedQuery;        // W_fixed mean(h)
  // Scratch for decisions.
  DecisionFeatures features;
  ActionSet actions;
  std::vector<float> nodeFeatures;     // dynamic decoders: NodeFeatures of the problem
  Floats distance, slack;  // dynamic decoders: this decision's in its columns, padded with 0
  Floats rival;            // `rivals`, `last`: this decision's RivalFeatures, padded with 0
  Floats last;             // `last`, `cover`: this decision's LastChanceFeatures, padded with 0
  Floats cover;            // `cover`: this decision's CoverFeatures, padded with 0
  Vec query, glimpse, heads, pooled;
  Floats logits, expScratch;  // width
  Floats compat;           // H x width
  // The dynamic features in the decision's columns.
  std::array<Floats, kMaxDynamicFeatures> columnFeatures;
  Mat otherRows;                       // pooled: (R - 1) x D
  int knownVersion = -1;               // dynamic missions: the known tasks encoded (Mission::KnownVersion)
  RobotsInTime inTime;                 // `last`, `cover`: the robots in time per task, across decisions
  // The columns a decision runs over: keys feature-major for the web's kernels, in tiles
  // natively (network_blocks_eigen.h).
#if defined(__wasm_simd128__)
  static constexpr int kTile = 0;
#else
  static constexpr int kTile = kBlock;
#endif
  LiveColumns<kBlock, kTile, Floats> live;
  FeasibleColumns<kBlock, kTile, Floats> few;  // a decision with few feasible nodes (natively)
#if defined(__wasm_simd128__)
  std::vector<float> ctxInput;         // [own | rest (| fleet hats)]
#endif
};

}  // namespace
}  // namespace mrta::infer::MRTA_ISA_NAMESPACE
