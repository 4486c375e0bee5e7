// Batched matrix products and fused attention for the attention layers, parallel over the batch.
//
// LibTorch 1.13 without MKL computes torch::bmm as a sequential loop over the batch, one
// small OpenBLAS call per matrix (201 x 16 x 201 for an AM head): 800 calls per product,
// each paying BLAS's threading overhead, at about 14 GFLOP/s, the largest share of an AM
// training step (docs/training.md). Here every matrix of the batch is one single-threaded
// Eigen product and the batch is split over LibTorch's threads.
#pragma once

#include <torch/torch.h>

namespace mrta::train {

/// a [..., m, k] x b [..., k, n] -> [..., m, n] (contiguous), with autograd. The batch
/// dimensions must be equal (no broadcasting); any strides. Falls back to torch::matmul
/// for other shapes, other dtypes than float32 or other devices than the CPU.
torch::Tensor BatchedMatmul(const torch::Tensor& a, const torch::Tensor& b);

/// softmax(q k^T) v over the last dimension, q, k [B, H, n, dk], v [B, H, n, dv] (any
/// strides), with autograd; fused per (instance, head). Falls back to the unfused torch
/// ops for other shapes or dtypes.
torch::Tensor Attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v);

}  // namespace mrta::train
