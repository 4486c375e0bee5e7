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

/// Kool's multi-head self-attention before W_o, fused per (instance, head), with
/// autograd: qkv [B, n, 3D] holds Q (already scaled by 1/sqrt(dk)), K and V side by side,
/// head h in columns h dk .. (h + 1) dk - 1 of each; returns softmax(Q_h K_h^T) V_h with
/// the heads side by side, [B, n, D]. Reads the heads in place (no transposed copies) and
/// keeps only the probabilities in memory.
torch::Tensor MultiHeadAttention(const torch::Tensor& qkv, int64_t heads);

/// The decoder's glimpse, fused per (mission, head), with autograd: query [B, T, D]
/// (already scaled by 1/sqrt(dk)), keys and values [B, N, D] (rows may have any stride,
/// as chunks of one projection), mask [B, T, N] (0 where feasible, -inf elsewhere; no
/// gradient) -> softmax(q_h K_h^T + mask) V_h, heads side by side, [B, T, D].
/// Infeasible nodes get probability exactly 0.
/// Dynamic decoders add, per head, the features' terms to the scores:
/// sum_f coefficients[b, h, t, f] features[b, f, t, j], with coefficients [B, H, T, F]
/// (with autograd) and features [B, F, T, N] (no gradient); none when undefined.
torch::Tensor Glimpse(const torch::Tensor& query, const torch::Tensor& keys, const torch::Tensor& values,
                      const torch::Tensor& mask, int64_t heads, const torch::Tensor& coefficients = {},
                      const torch::Tensor& features = {});

/// x [..., K] W^T + bias: torch::nn::functional::linear, with autograd, with the rows of x
/// split over LibTorch's threads, each block one single-threaded BLAS product. The
/// trainer runs OpenBLAS on one thread (infer::SingleThreadedBlas), so LibTorch's own
/// products of the large [B n, K] activations would use one core of two. `bias` may be
/// undefined. Falls back to torch's linear below kParallelLinearRows rows, for other
/// dtypes or devices.
torch::Tensor Linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias = {});
/// relu(Linear(x, weight, bias)), the ReLU applied to each row block as it is computed
/// (and its gradient in the backward): no separate passes over the activations.
torch::Tensor LinearRelu(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias = {});
constexpr int64_t kParallelLinearRows = 512;

}  // namespace mrta::train
