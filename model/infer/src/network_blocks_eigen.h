// The decision's block kernels on Eigen, for network_kernels.cpp in native builds (each
// instruction-set variant compiles them with its own vector width: docs/model.md,
// "Instruction sets"). The web build's are in network_simd128.h.
#pragma once

#include <cstddef>

#include <Eigen/Dense>

#include "mrta/sim/mission.h"

// Natively the kernels may inline (the web build's keep their own functions).
#define MRTA_KERNEL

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

/// out[j] = scale * sum_c w[c] * column j's row c (+ add[j]) for j < width (a multiple of
/// kBlock), over `tiles` in GatherColumns<kBlock>'s layout (tiles of kBlock columns,
/// `tileFloats` apart; row c of a tile at c * kBlock): a matrix-vector product a block
/// of nodes at a time, so that the accumulators stay in registers and each block reads
/// one contiguous run.
template <int kBlock>
void ProjectTiles(const float* tiles, int width, int tileFloats, const float* w, int n, float scale, const float* add,
                  float* out) {
  using Block = Eigen::Array<float, kBlock, 1>;
  for (int j0 = 0; j0 < width; j0 += kBlock) {
    const float* tile = tiles + static_cast<size_t>(j0 / kBlock) * tileFloats;
    auto col = [&](int c) { return Eigen::Map<const Block>(tile + static_cast<size_t>(c) * kBlock); };
    // Four partial sums: independent chains of fused multiply-adds.
    Block a0 = Block::Zero(), a1 = Block::Zero(), a2 = Block::Zero(), a3 = Block::Zero();
    int c = 0;
    for (; c + 4 <= n; c += 4) {
      a0 += w[c] * col(c);
      a1 += w[c + 1] * col(c + 1);
      a2 += w[c + 2] * col(c + 2);
      a3 += w[c + 3] * col(c + 3);
    }
    for (; c < n; ++c) a0 += w[c] * col(c);
    Eigen::Map<Block> o(out + j0);
    o = ((a0 + a1) + (a2 + a3)) * scale;
    if (add) o += Eigen::Map<const Block>(add + j0);
  }
}

/// The glimpse's compatibilities for every head at once, for H heads of DK dimensions
/// known at compile time (the default 8 x 16), over keys in GatherColumns<kBlock>'s
/// layout (H * DK rows): a SIMD packet of nodes at a time keeps H accumulators in
/// registers (Eigen's packets, the same multiply-adds as its array expressions).
/// compat[h * width + j] = scale * q_h . K_h[j] + penalty[j].
template <int kBlock, int H, int DK>
void CompatFixed(const float* keys, int width, const float* q, float scale, const float* penalty, float* compat) {
  namespace ei = Eigen::internal;
  using Packet = typename ei::packet_traits<float>::type;
  constexpr int kLanes = static_cast<int>(sizeof(Packet) / sizeof(float));
  static_assert(kBlock % kLanes == 0, "a block is whole packets");
  const Packet s = ei::pset1<Packet>(scale);
  for (int j0 = 0; j0 < width; j0 += kBlock) {
    const float* tile = keys + static_cast<size_t>(j0) * H * DK;
    for (int l = 0; l < kBlock; l += kLanes) {
      Packet acc[H];
      for (int h = 0; h < H; ++h) acc[h] = ei::pset1<Packet>(0.0f);
      for (int dd = 0; dd < DK; ++dd) {
        for (int h = 0; h < H; ++h) {
          const Packet k = ei::ploadu<Packet>(tile + static_cast<size_t>(h * DK + dd) * kBlock + l);
          acc[h] = ei::padd(acc[h], ei::pmul(ei::pset1<Packet>(q[h * DK + dd]), k));
        }
      }
      const Packet pen = ei::ploadu<Packet>(penalty + j0 + l);
      for (int h = 0; h < H; ++h) ei::pstoreu(compat + static_cast<size_t>(h) * width + j0 + l, ei::padd(ei::pmul(acc[h], s), pen));
    }
  }
}

/// heads_h = sum over the feasible nodes i < count of attention_h[column[i]] V_h[i], H
/// accumulators in registers, where node i's values are row valueRow[i] of `values`
/// (H * DK floats a row).
template <int H, int DK>
void WeightedValuesFixed(const float* values, const int* valueRow, const float* attention, int width, const int* column,
                         int count, float* out) {
  using Seg = Eigen::Array<float, DK, 1>;
  Seg acc[H];
  for (int h = 0; h < H; ++h) acc[h].setZero();
  for (int i = 0; i < count; ++i) {
    const size_t at = static_cast<size_t>(column[i]);
    const float* v = values + static_cast<size_t>(valueRow[i]) * H * DK;
    for (int h = 0; h < H; ++h) acc[h] += attention[static_cast<size_t>(h) * width + at] * Eigen::Map<const Seg>(v + h * DK);
  }
  for (int h = 0; h < H; ++h) Eigen::Map<Seg>(out + h * DK) = acc[h];
}

}  // namespace
}  // namespace mrta::infer::MRTA_ISA_NAMESPACE
