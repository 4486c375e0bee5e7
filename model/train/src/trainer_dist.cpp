// Data-parallel training (docs/training.md#many-machines): the trainer's collectives.
#include <algorithm>
#include <stdexcept>

#include "trainer_impl.h"

namespace mrta::train {

// Data-parallel runs (docs/training.md#many-machines). Each collective below is reached
// by every rank in the same order: errors are agreed on before anyone goes on.

void Trainer::Impl::Join(const TrainConfig& c) {
  comm = ProcessCommunicator(c.distTimeoutS, &localRanks);
  if (comm && c.batch / c.samples < comm->WorldSize()) {
    throw std::invalid_argument("train config: batch / samples = " + std::to_string(c.batch / c.samples) +
                                " instances per step cannot be shared by " + std::to_string(comm->WorldSize()) + " ranks");
  }
}

void Trainer::Impl::Agree(std::exception_ptr failure) const {
  if (comm) {
    const std::vector<int> one(comm->WorldSize(), 1);
    const std::vector<double> failed = comm->AllGather({failure ? 1.0 : 0.0}, one);
    for (int r = 0; r < comm->WorldSize() && !failure; ++r) {
      if (failed[r] != 0) throw std::runtime_error("distributed: rank " + std::to_string(r) + " could not start the run (see its message)");
    }
  }
  if (failure) std::rethrow_exception(failure);
}

void Trainer::Impl::ShareState() {
  // Rank 0's weights, Adam's state, baseline and counters (its checkpoint, in memory), so
  // that every rank starts from the same bits whatever it read or drew itself.
  std::string bytes = Writer() ? StateBytes() : std::string();
  comm->Broadcast(&bytes, 0);
  if (!Writer()) Load(bytes);
}

bool Trainer::Impl::StopAsked(const std::atomic<bool>* stop) const {
  const bool local = stop && stop->load();
  return comm ? comm->Any(local) : local;
}

void Trainer::Impl::CheckSameWeights(const infer::WeightFile& weights) const {
  // Every rank must hold rank 0's bits (identical steps); a hash of the weights says so.
  uint64_t hash = 1469598103934665603ULL;  // FNV-1a
  for (const char c : weights.Serialize()) hash = (hash ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  const std::vector<int> two(comm->WorldSize(), 2);
  const std::vector<double> all = comm->AllGather({double(hash >> 32), double(hash & 0xffffffffULL)}, two);
  for (int r = 1; r < comm->WorldSize(); ++r) {
    if (all[2 * r] != all[0] || all[2 * r + 1] != all[1]) {
      throw std::runtime_error("distributed: rank " + std::to_string(r) + "'s weights differ from rank 0's after epoch " +
                               std::to_string(epoch));
    }
  }
}

void Trainer::Impl::AllReduceGradients() {
  // One flat bucket: the sum of every rank's gradient (each its shard's share of the
  // step's loss), written back, so that every rank clips and steps on the same bits.
  std::vector<torch::Tensor> grads;
  for (torch::Tensor& p : net->parameters()) {
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad().view(-1));
  }
  torch::Tensor flat = torch::cat(grads).contiguous();
  comm->AllReduceSum(flat.data_ptr<float>(), static_cast<size_t>(flat.numel()));
  int64_t at = 0;
  for (torch::Tensor& p : net->parameters()) {
    const int64_t n = p.numel();
    p.mutable_grad().view(-1).copy_(flat.slice(0, at, at + n));
    at += n;
  }
}

}  // namespace mrta::train
