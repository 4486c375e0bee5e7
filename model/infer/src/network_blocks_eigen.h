// The decision's block kernels on Eigen, for network_kernels.cpp in native builds (each
// instruction-set variant compiles them with its own vector width: docs/model.md,
// "Instruction sets"). The web build's are in network_simd128.h.
#pragma once

#include <cstddef>

#include <Eigen/Dense>

#include "mrta/sim/mission.h"

namespace mrta::infer::MRTA_ISA_NAMESPACE {
namespace {

void Exp(float* x, int n) {
  Eigen::Map<Eigen::ArrayXf> a(x, n);
  a = a.exp();
}
void Tanh(float* x, int n) {
  Eigen::Map<Eigen::ArrayXf> a(x, n);
  a = a.tanh();
}

/// out[j] = scale * sum_c w[c] * cols[c * stride + j] (+ add[j]) for j < stride (a multiple
/// of kBlock): a matrix-vector product over feature-major columns, a block of nodes at a
/// time so that the accumulators stay in registers.
template <int kBlock>
void ProjectBlocks(const float* cols, int stride, const float* w, int n, float scale, const float* add, float* out) {
  using Block = Eigen::Array<float, kBlock, 1>;
  auto col = [&](int c, int j0) { return Eigen::Map<const Block>(cols + static_cast<size_t>(c) * stride + j0); };
  for (int j0 = 0; j0 < stride; j0 += kBlock) {
    // Four partial sums: independent chains of fused multiply-adds.
    Block a0 = Block::Zero(), a1 = Block::Zero(), a2 = Block::Zero(), a3 = Block::Zero();
    int c = 0;
    for (; c + 4 <= n; c += 4) {
      a0 += w[c] * col(c, j0);
      a1 += w[c + 1] * col(c + 1, j0);
      a2 += w[c + 2] * col(c + 2, j0);
      a3 += w[c + 3] * col(c + 3, j0);
    }
    for (; c < n; ++c) a0 += w[c] * col(c, j0);
    Eigen::Map<Block> o(out + j0);
    o = ((a0 + a1) + (a2 + a3)) * scale;
    if (add) o += Eigen::Map<const Block>(add + j0);
  }
}

/// The glimpse's compatibilities for every head at once, for H heads of DK dimensions
/// known at compile time (the default 8 x 16): a block of nodes keeps H accumulators in
/// registers. compat[h * stride + j] = scale * q_h . K_h[j] + penalty[j].
template <int kBlock, int H, int DK>
void CompatFixed(const float* keys, int stride, const float* q, float scale, const float* penalty, float* compat) {
  using Block = Eigen::Array<float, kBlock, 1>;
  for (int j0 = 0; j0 < stride; j0 += kBlock) {
    Block acc[H];
    for (int h = 0; h < H; ++h) acc[h].setZero();
    for (int dd = 0; dd < DK; ++dd) {
      for (int h = 0; h < H; ++h) {
        acc[h] += q[h * DK + dd] * Eigen::Map<const Block>(keys + static_cast<size_t>(h * DK + dd) * stride + j0);
      }
    }
    const Eigen::Map<const Block> pen(penalty + j0);
    for (int h = 0; h < H; ++h) Eigen::Map<Block>(compat + static_cast<size_t>(h) * stride + j0) = acc[h] * scale + pen;
  }
}

/// heads_h = sum over the feasible j of attention_h[j] V_h[j], H accumulators in registers.
/// `compact`: attention column i belongs to node feasible[i]; otherwise column j to node j.
template <int H, int DK>
void WeightedValuesFixed(const float* values, const float* attention, int stride, const sim::NodeSpan& feasible,
                         bool compact, float* out) {
  using Seg = Eigen::Array<float, DK, 1>;
  Seg acc[H];
  for (int h = 0; h < H; ++h) acc[h].setZero();
  for (size_t i = 0; i < feasible.size(); ++i) {
    const int j = feasible[i];
    const size_t column = compact ? i : static_cast<size_t>(j);
    const float* v = values + static_cast<size_t>(j) * H * DK;
    for (int h = 0; h < H; ++h) acc[h] += attention[static_cast<size_t>(h) * stride + column] * Eigen::Map<const Seg>(v + h * DK);
  }
  for (int h = 0; h < H; ++h) Eigen::Map<Seg>(out + h * DK) = acc[h];
}

}  // namespace
}  // namespace mrta::infer::MRTA_ISA_NAMESPACE
