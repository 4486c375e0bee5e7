// WebAssembly SIMD128 kernels of the networks' forward pass, for network_kernels.cpp in
// the web build only (em++ -msimd128; model/CMakeLists.txt). There Eigen runs scalar
// (its SSE path emits x86 inline asm under clang: docs/model.md, "Speed"), so the
// encoders' products and the decision's loops are written here with SIMD128 intrinsics.
// WebAssembly has no fused multiply-add (relaxed SIMD is not in Emscripten 3.1.6): every
// kernel multiplies and adds. Each output of a product is one sequential sum over its
// inner dimension, so it does not depend on where a matrix starts or how it is blocked.
// Native builds never include this file; their arithmetic is Eigen's.
#pragma once

#if !defined(__wasm_simd128__)
#error "network_simd128.h is the web build's (-msimd128)"
#endif

#include <wasm_simd128.h>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

#include "mrta/sim/mission.h"

// Every kernel stays a function of its own: V8's optimising compiler allocates registers
// worse in one large function, and inlined into LogProbs ProjectBlocks alone took a
// decision from 12.8 to 16.8 us (node 20, 2026-12-18).
#define MRTA_KERNEL __attribute__((noinline))

namespace mrta::infer::MRTA_ISA_NAMESPACE {
namespace {

// Cephes' single-precision exp polynomial (relative error ~1e-7); -inf gives exactly 0.
// The clamp uses pmin/pmax (one instruction each; no NaN reaches here), not min/max,
// which V8 expands to handle NaN and signed zeros.
inline v128_t ExpLanes(v128_t in) {
  const v128_t v = wasm_f32x4_pmin(wasm_f32x4_pmax(in, wasm_f32x4_splat(-87.3f)), wasm_f32x4_splat(88.3f));
  const v128_t fx = wasm_f32x4_floor(wasm_f32x4_add(wasm_f32x4_mul(v, wasm_f32x4_splat(1.44269504088896341f)),
                                                    wasm_f32x4_splat(0.5f)));
  v128_t r = wasm_f32x4_sub(v, wasm_f32x4_mul(fx, wasm_f32x4_splat(0.693359375f)));
  r = wasm_f32x4_add(r, wasm_f32x4_mul(fx, wasm_f32x4_splat(2.12194440e-4f)));
  const v128_t z = wasm_f32x4_mul(r, r);
  v128_t y = wasm_f32x4_splat(1.9875691500e-4f);
  for (float k : {1.3981999507e-3f, 8.3334519073e-3f, 4.1665795894e-2f, 1.6666665459e-1f, 5.0000001201e-1f}) {
    y = wasm_f32x4_add(wasm_f32x4_mul(y, r), wasm_f32x4_splat(k));
  }
  y = wasm_f32x4_add(wasm_f32x4_add(wasm_f32x4_mul(y, z), r), wasm_f32x4_splat(1.0f));
  const v128_t scale = wasm_i32x4_shl(wasm_i32x4_add(wasm_i32x4_trunc_sat_f32x4(fx), wasm_i32x4_splat(127)), 23);
  const v128_t out = wasm_f32x4_mul(y, scale);
  return wasm_v128_andnot(out, wasm_f32x4_lt(in, wasm_f32x4_splat(-87.3f)));  // zero where in < -87.3
}

/// x = exp(x - shift), n % 4 == 0.
MRTA_KERNEL void ExpShifted(float* x, int n, float shift) {
  const v128_t s = wasm_f32x4_splat(shift);
  for (int i = 0; i < n; i += 4) wasm_v128_store(x + i, ExpLanes(wasm_f32x4_sub(wasm_v128_load(x + i), s)));
}

/// x = tanh(x) = 1 - 2 / (exp(2x) + 1), n % 4 == 0.
MRTA_KERNEL void Tanh(float* x, int n) {
  const v128_t one = wasm_f32x4_splat(1.0f), two = wasm_f32x4_splat(2.0f);
  for (int i = 0; i < n; i += 4) {
    const v128_t e = ExpLanes(wasm_f32x4_mul(two, wasm_v128_load(x + i)));
    wasm_v128_store(x + i, wasm_f32x4_sub(one, wasm_f32x4_div(two, wasm_f32x4_add(e, one))));
  }
}

/// The largest of x[0, n), n % 4 == 0, none NaN (the order of a max does not matter).
MRTA_KERNEL float MaxOf(const float* x, int n) {
  v128_t m0 = wasm_v128_load(x), m1 = m0;
  int i = 4;
  for (; i + 8 <= n; i += 8) {
    m0 = wasm_f32x4_pmax(m0, wasm_v128_load(x + i));
    m1 = wasm_f32x4_pmax(m1, wasm_v128_load(x + i + 4));
  }
  for (; i < n; i += 4) m0 = wasm_f32x4_pmax(m0, wasm_v128_load(x + i));
  m0 = wasm_f32x4_pmax(m0, m1);
  float best = wasm_f32x4_extract_lane(m0, 0);
  for (float v : {wasm_f32x4_extract_lane(m0, 1), wasm_f32x4_extract_lane(m0, 2), wasm_f32x4_extract_lane(m0, 3)}) {
    best = v > best ? v : best;
  }
  return best;
}

/// x = x * scale + add (add may be null), n % 4 == 0.
MRTA_KERNEL void ScaleAdd(float* x, int n, float scale, const float* add) {
  const v128_t s = wasm_f32x4_splat(scale);
  for (int i = 0; i < n; i += 4) {
    v128_t v = wasm_f32x4_mul(wasm_v128_load(x + i), s);
    if (add) v = wasm_f32x4_add(v, wasm_v128_load(add + i));
    wasm_v128_store(x + i, v);
  }
}

/// The sum of x[0, n), n % 4 == 0, in four running sums by lane.
MRTA_KERNEL float SumOf(const float* x, int n) {
  v128_t s = wasm_f32x4_splat(0.0f);
  for (int i = 0; i < n; i += 4) s = wasm_f32x4_add(s, wasm_v128_load(x + i));
  return (wasm_f32x4_extract_lane(s, 0) + wasm_f32x4_extract_lane(s, 1)) +
         (wasm_f32x4_extract_lane(s, 2) + wasm_f32x4_extract_lane(s, 3));
}

/// x = x / divisor, n % 4 == 0.
MRTA_KERNEL void Divide(float* x, int n, float divisor) {
  const v128_t s = wasm_f32x4_splat(divisor);
  for (int i = 0; i < n; i += 4) wasm_v128_store(x + i, wasm_f32x4_div(wasm_v128_load(x + i), s));
}

/// y[r] += sum over c of x[c] * wt[c * rows + r] for r < rows (rows % 4 == 0): a
/// matrix-vector product y += W x with W stored transposed (column c of W contiguous), 32
/// outputs at a time in registers, so no horizontal sums.
MRTA_KERNEL void AddColumns(const float* wt, int rows, int cols, const float* x, float* y) {
  int r0 = 0;
  for (; r0 + 32 <= rows; r0 += 32) {
    v128_t acc[8];
    for (int k = 0; k < 8; ++k) acc[k] = wasm_v128_load(y + r0 + 4 * k);
    for (int c = 0; c < cols; ++c) {
      const v128_t xc = wasm_f32x4_splat(x[c]);
      const float* w = wt + static_cast<size_t>(c) * rows + r0;
      for (int k = 0; k < 8; ++k) acc[k] = wasm_f32x4_add(acc[k], wasm_f32x4_mul(xc, wasm_v128_load(w + 4 * k)));
    }
    for (int k = 0; k < 8; ++k) wasm_v128_store(y + r0 + 4 * k, acc[k]);
  }
  for (; r0 < rows; r0 += 4) {
    v128_t acc = wasm_v128_load(y + r0);
    for (int c = 0; c < cols; ++c) {
      acc = wasm_f32x4_add(acc, wasm_f32x4_mul(wasm_f32x4_splat(x[c]), wasm_v128_load(wt + static_cast<size_t>(c) * rows + r0)));
    }
    wasm_v128_store(y + r0, acc);
  }
}

/// out[j] = scale * sum_c w[c] * cols[c * stride + j] (+ add[j]) for j < stride (a multiple
/// of kNodes): a matrix-vector product over feature-major columns, kNodes nodes at a time
/// with their accumulators in registers.
template <int kNodes>
MRTA_KERNEL void ProjectBlocks(const float* cols, int stride, const float* w, int n, float scale, const float* add, float* out) {
  constexpr int kLanes = kNodes / 4;
  for (int j0 = 0; j0 < stride; j0 += kNodes) {
    v128_t acc[kLanes];
    for (v128_t& a : acc) a = wasm_f32x4_splat(0.0f);
    for (int c = 0; c < n; ++c) {
      const v128_t wc = wasm_f32x4_splat(w[c]);
      const float* col = cols + static_cast<size_t>(c) * stride + j0;
      for (int k = 0; k < kLanes; ++k) acc[k] = wasm_f32x4_add(acc[k], wasm_f32x4_mul(wc, wasm_v128_load(col + 4 * k)));
    }
    const v128_t sc = wasm_f32x4_splat(scale);
    for (int k = 0; k < kLanes; ++k) {
      v128_t o = wasm_f32x4_mul(acc[k], sc);
      if (add) o = wasm_f32x4_add(o, wasm_v128_load(add + j0 + 4 * k));
      wasm_v128_store(out + j0 + 4 * k, o);
    }
  }
}

/// out[0, dk) = sum over i < count of a[column[i]] * values[node[i] * ld + offset + (0, dk)]:
/// one head's attention-weighted values, sixteen dimensions (the default) in registers.
MRTA_KERNEL void WeightedValuesSimd(const float* values, int ld, const float* a, const int* node, const int* column, int count,
                        int offset, int dk, float* out) {
  if (dk != 16) {
    std::fill(out, out + dk, 0.0f);
    for (int i = 0; i < count; ++i) {
      const float* v = values + static_cast<size_t>(node[i]) * ld + offset;
      for (int c = 0; c < dk; ++c) out[c] += a[column[i]] * v[c];
    }
    return;
  }
  v128_t a0 = wasm_f32x4_splat(0.0f), a1 = a0, a2 = a0, a3 = a0;
  for (int i = 0; i < count; ++i) {
    const v128_t aj = wasm_f32x4_splat(a[column[i]]);
    const float* v = values + static_cast<size_t>(node[i]) * ld + offset;
    a0 = wasm_f32x4_add(a0, wasm_f32x4_mul(aj, wasm_v128_load(v)));
    a1 = wasm_f32x4_add(a1, wasm_f32x4_mul(aj, wasm_v128_load(v + 4)));
    a2 = wasm_f32x4_add(a2, wasm_f32x4_mul(aj, wasm_v128_load(v + 8)));
    a3 = wasm_f32x4_add(a3, wasm_f32x4_mul(aj, wasm_v128_load(v + 12)));
  }
  wasm_v128_store(out, a0);
  wasm_v128_store(out + 4, a1);
  wasm_v128_store(out + 8, a2);
  wasm_v128_store(out + 12, a3);
}

/// A block of R rows by 4 V columns of C = A B: R x V accumulators in registers, one
/// sequential sum over p per output.
template <int R, int V>
inline void GemmBlock(int k, const float* a, int lda, const float* b, int ldb, float* c, int ldc) {
  v128_t acc[R][V];
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < V; ++v) acc[r][v] = wasm_f32x4_splat(0.0f);
  }
  for (int p = 0; p < k; ++p) {
    v128_t bv[V];
    for (int v = 0; v < V; ++v) bv[v] = wasm_v128_load(b + static_cast<size_t>(p) * ldb + 4 * v);
    for (int r = 0; r < R; ++r) {
      const v128_t ar = wasm_v128_load32_splat(a + static_cast<size_t>(r) * lda + p);
      for (int v = 0; v < V; ++v) acc[r][v] = wasm_f32x4_add(acc[r][v], wasm_f32x4_mul(ar, bv[v]));
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < V; ++v) wasm_v128_store(c + static_cast<size_t>(r) * ldc + 4 * v, acc[r][v]);
  }
}

/// Columns [j, j + 4 V) of C = A B, R rows at a time (then one at a time).
template <int R, int V>
void GemmPanel(int m, int k, const float* a, int lda, const float* b, int ldb, float* c, int ldc, int j) {
  int i = 0;
  auto row = [&](int r) { return a + static_cast<size_t>(r) * lda; };
  auto out = [&](int r) { return c + static_cast<size_t>(r) * ldc + j; };
  for (; i + R <= m; i += R) GemmBlock<R, V>(k, row(i), lda, b + j, ldb, out(i), ldc);
  for (; i < m; ++i) GemmBlock<1, V>(k, row(i), lda, b + j, ldb, out(i), ldc);
}

/// C = A B for row-major A [m, k], B [k, n], C [m, n] with leading dimensions lda, ldb,
/// ldc: panels of 8 columns of B (4 KB for k = 128, kept in L1) against 4 rows of A at a
/// time. (6 x 8 and 4 x 12 blocks, 12 accumulators, ran slower under V8: spilled registers.)
MRTA_KERNEL void Gemm(int m, int n, int k, const float* a, int lda, const float* b, int ldb, float* c, int ldc) {
  int j = 0;
  for (; j + 8 <= n; j += 8) GemmPanel<4, 2>(m, k, a, lda, b, ldb, c, ldc, j);
  for (; j + 4 <= n; j += 4) GemmPanel<4, 1>(m, k, a, lda, b, ldb, c, ldc, j);
  for (; j < n; ++j) {  // a last 1 to 3 columns (the AM's compatibilities, N + 1 of them)
    for (int i = 0; i < m; ++i) {
      float s = 0.0f;
      for (int p = 0; p < k; ++p) s += a[static_cast<size_t>(i) * lda + p] * b[static_cast<size_t>(p) * ldb + j];
      c[static_cast<size_t>(i) * ldc + j] = s;
    }
  }
}

/// out [cols, rows] = in [rows, cols] transposed (row-major both, out's rows `ldo` apart).
MRTA_KERNEL void Transpose(const float* in, int rows, int cols, float* out, int ldo) {
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) out[static_cast<size_t>(c) * ldo + r] = in[static_cast<size_t>(r) * cols + c];
  }
}

/// y [m, n] = x [m, k] w^T for row-major w [n, k]: w transposed once (n k values against
/// the product's m n k multiply-adds), then Gemm.
MRTA_KERNEL void TimesTransposedSimd(const float* x, int m, int k, const float* w, int n, float* y) {
  thread_local std::vector<float> wt;
  wt.resize(static_cast<size_t>(k) * n);
  Transpose(w, n, k, wt.data(), n);
  Gemm(m, n, k, x, k, wt.data(), n, y, n);
}


/// Rows [r0, r1) of one of Kool's attention heads (the AM encoder): cat[:, head hd] =
/// softmax(Q_hd K_hd^T * norm) V_hd for row-major Q, K, V and cat [n, d], heads of dk
/// columns. A row's numbers are the same in any block of rows (Gemm's rows are independent).
MRTA_KERNEL void AttentionHeadSimd(const float* q, const float* k, const float* v, int n, int d, int dk, int hd, int r0, int r1,
                                   float norm, float* cat) {
  const int ld = (n + 3) / 4 * 4, rows = r1 - r0;  // the compatibilities' rows padded with -inf
  std::vector<float> kt(static_cast<size_t>(dk) * n), a(static_cast<size_t>(rows) * ld);
  for (int j = 0; j < n; ++j) {
    for (int c = 0; c < dk; ++c) kt[static_cast<size_t>(c) * n + j] = k[static_cast<size_t>(j) * d + hd * dk + c];
  }
  Gemm(rows, n, dk, q + static_cast<size_t>(r0) * d + hd * dk, d, kt.data(), n, a.data(), ld);
  for (int i = 0; i < rows; ++i) {
    float* row = a.data() + static_cast<size_t>(i) * ld;
    std::fill(row + n, row + ld, -std::numeric_limits<float>::infinity());
    ScaleAdd(row, ld, norm, nullptr);
    ExpShifted(row, ld, MaxOf(row, ld));
    Divide(row, ld, SumOf(row, ld));
  }
  Gemm(rows, dk, n, a.data(), ld, v + hd * dk, d, cat + static_cast<size_t>(r0) * d + hd * dk, d);
}

}  // namespace
}  // namespace mrta::infer::MRTA_ISA_NAMESPACE
