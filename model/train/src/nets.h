// LibTorch networks of CAM and AM (docs/model.md), batched over missions. Private to
// mrta_train and its tests: the public headers of mrta_train expose no torch types.
// Parameter names equal infer::ArchitectureTensors(), so weights move to and from
// WeightFile by name.
#pragma once

#include <torch/torch.h>

#include "mrta/infer/config.h"
#include "mrta/infer/weights.h"

namespace mrta::train {

/// Kool's multi-head attention layer with batch normalisation and feed-forward.
struct AttentionLayerImpl : torch::nn::Module {
  AttentionLayerImpl(int embed, int heads, int feedForward);
  torch::Tensor forward(const torch::Tensor& h);  // [B, n, D] -> [B, n, D]

  int heads;
  torch::nn::Linear wq{nullptr}, wk{nullptr}, wv{nullptr}, wo{nullptr}, ff1{nullptr}, ff2{nullptr};
  torch::nn::BatchNorm1d bn1{nullptr}, bn2{nullptr};
};
TORCH_MODULE(AttentionLayer);

/// Decoder inputs of T decisions of B missions (T = 1 when stepping).
struct DecisionBatch {
  torch::Tensor current;  ///< [B, T] int64: the deciding robot's node
  torch::Tensor own;      ///< [B, T, 3]
  torch::Tensor robots;   ///< paper: [B, T, 4R]; pooled: [B, T, 1] (the others' count / 20)
  torch::Tensor others;   ///< pooled: [B, T, R - 1, 5]; undefined for paper
  torch::Tensor othersMask; ///< pooled: [B, T, R - 1] bool, true = a robot (fleets of several sizes)
  torch::Tensor feasible; ///< [B, T, N + 1] bool
  torch::Tensor rivals;   ///< `rivals`, `last`, `cover` decoders: [B, T, N + 1] float, infer::RivalFeatures
  torch::Tensor last;     ///< `last`, `cover` decoders: [B, T, N + 1] float, infer::LastChanceFeatures
  torch::Tensor cover;    ///< `cover` decoders: [B, T, N + 1] float, infer::CoverFeatures
  torch::Tensor fleet;    ///< `hat` fleet code: [B, T, kFleetCodes] float, infer::FleetHats (FleetTensor)
};

/// What the decoder precomputes once per mission.
struct Precomputed {
  torch::Tensor h;           ///< [B, N+1, D]
  torch::Tensor fixedQuery;  ///< [B, D]
  torch::Tensor keys, values, logitKeys;  ///< [B, N+1, D]
  torch::Tensor nodes;       ///< [B, N+1, 3] node features (dynamic decoders)
};

class PolicyNetImpl : public torch::nn::Module {
 public:
  explicit PolicyNetImpl(const infer::ModelConfig& config);

  const infer::ModelConfig& config() const { return m_config; }
  /// nodes [B, N+1, 3] (depot row: x, y, 0); neighbours [B, N, k] int64 node indices
  /// (CAM only; may be undefined for AM) -> embeddings [B, N+1, D].
  torch::Tensor Encode(const torch::Tensor& nodes, const torch::Tensor& neighbours);
  /// `nodes` are Encode()'s node features (needed by dynamic decoders, else may be undefined).
  /// `known` [B, N+1] bool (optional): the rows a dynamic mission's encoder saw; the
  /// others are zeroed and the fixed context is the mean over the known rows, as infer's
  /// EncodeKnown.
  Precomputed Precompute(const torch::Tensor& h, const torch::Tensor& nodes, const torch::Tensor& known = {});
  /// Log-probabilities [B, T, N+1] (-inf where infeasible).
  torch::Tensor LogProbs(const Precomputed& pre, const DecisionBatch& d);

  /// Copies every parameter and batch-norm statistic into a WeightFile and back.
  infer::WeightFile ToWeights();
  void LoadWeights(const infer::WeightFile& weights);

 private:
  infer::ModelConfig m_config;

 public:
  // Layers, public for tests. Containers "enc" and "dec" give the parameter names.
  std::shared_ptr<torch::nn::Module> enc, dec;
  torch::nn::Linear depot{nullptr}, camD{nullptr}, camNb{nullptr}, camF{nullptr}, amInit{nullptr};
  torch::nn::ModuleList layers{nullptr};
  torch::nn::Linear fixed{nullptr}, node{nullptr}, out{nullptr}, ctx{nullptr}, other{nullptr};
  torch::nn::Linear dynGlimpse{nullptr}, dynLogit{nullptr};  // dynamic: Linear(F -> D), no bias
  torch::nn::Linear fleet{nullptr};  // `hat` fleet code: Linear(kFleetCodes -> D), no bias
};
TORCH_MODULE(PolicyNet);

/// DecisionBatch::cover from rollout codes (RolloutBatch::cover, infer::CoverCode):
/// 1 / code, 0 where the code is 0; the same floats infer::CoverFeatures computed.
torch::Tensor CoverTensor(const std::vector<uint8_t>& codes, std::vector<int64_t> shape);
struct RolloutBatch;
/// DecisionBatch::othersMask of a pooled rollout's decisions [B, T, R - 1]: the first
/// RolloutBatch::otherCount rows of each (the others not lost).
torch::Tensor OthersMask(const RolloutBatch& r);
/// The decoder's inputs of every recorded decision of a rollout (B x T) by a fleet of
/// `fleet` robots: views of `r`'s arrays where the types allow (r must outlive them).
DecisionBatch RecordedDecisions(const infer::ModelConfig& model, const RolloutBatch& r, int fleet);
/// DecisionBatch::fleet for B missions of T decisions with `robots` robots: infer::FleetHats.
torch::Tensor FleetTensor(int robots, int64_t b, int64_t t);

class Communicator;
/// Data-parallel training: batch normalisation in training mode over every rank's batch
/// (its sums all-reduced forward and backward), as one process normalising the whole
/// batch; null (the default) normalises over this process's. Process-wide: set by the
/// trainer; every rank's passes must then run in the same order.
void SetBatchNormCommunicator(Communicator* comm);

/// Kool's initialisation: every parameter uniform in +-1/sqrt(last dimension), batch
/// normalisation at gain 1 and shift 0 (PyTorch's defaults, which Kool's code keeps).
void KoolInit(torch::nn::Module& module);

/// The CAM encoder literally as the paper writes it (W_f applied to each of the k + 1
/// vectors, then summed), for testing that PolicyNet's factored form equals it.
torch::Tensor CamEncodeLiteral(PolicyNetImpl& net, const torch::Tensor& nodes, const torch::Tensor& neighbours);

}  // namespace mrta::train
