// The Eigen kernels of bmm.cpp: batched products and the fused attentions, per matrix or
// per (instance, head), serial. Compiled once per instruction-set variant into namespace
// MRTA_ISA_NAMESPACE (model/CMakeLists.txt); everything but Kernels() is in an anonymous
// namespace and the build makes every other symbol of the variant's object local, so the
// variants' copies of Eigen's templates never meet at link time (bmm_kernels.h).
#define EIGEN_DONT_PARALLELIZE
#include "bmm_kernels.h"

#include <Eigen/Dense>

#include "mrta/infer/blas.h"

#if !defined(MRTA_ISA_NAMESPACE)
#error "compile bmm_kernels.cpp through mrta_add_isa_kernels (model/CMakeLists.txt)"
#endif

namespace mrta::train::MRTA_ISA_NAMESPACE {

namespace {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ColMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
using RowMap = Eigen::Map<const RowMat, 0, Eigen::OuterStride<>>;
using ColMap = Eigen::Map<const ColMat, 0, Eigen::OuterStride<>>;

template <class MapA, class MapB>
void MultiplyAs(const BatchOperand& a, const BatchOperand& b, float* out, int64_t begin, int64_t end) {
  const int64_t m = a.rows, k = a.cols, n = b.cols;
  const int64_t strideA = a.rowMajor ? k : m, strideB = b.rowMajor ? n : k;
  for (int64_t i = begin; i < end; ++i) {
    const MapA ma(a.Matrix(i), m, k, Eigen::OuterStride<>(strideA));
    const MapB mb(b.Matrix(i), k, n, Eigen::OuterStride<>(strideB));
    Eigen::Map<RowMat> mo(out + i * m * n, m, n);
    mo.noalias() = ma * mb;
  }
}

void Multiply(const BatchOperand& a, const BatchOperand& b, float* out, int64_t begin, int64_t end) {
  if (a.rowMajor && b.rowMajor) MultiplyAs<RowMap, RowMap>(a, b, out, begin, end);
  else if (a.rowMajor) MultiplyAs<RowMap, ColMap>(a, b, out, begin, end);
  else if (b.rowMajor) MultiplyAs<ColMap, RowMap>(a, b, out, begin, end);
  else MultiplyAs<ColMap, ColMap>(a, b, out, begin, end);
}

using StridedMap = Eigen::Map<const RowMat, 0, Eigen::OuterStride<>>;
using StridedOut = Eigen::Map<RowMat, 0, Eigen::OuterStride<>>;

/// out = a b, or a^T b, for a head's [m, n] probabilities (or their gradient) `a`, dense
/// row-major, and b [n, dk] (or [m, dk]). Single-threaded OpenBLAS computes these products
/// of a long inner dimension and dk = 16 columns at 1.3-1.45 times Eigen's speed on this
/// machine (infer::BlasGemm), Eigen the ones of inner dimension dk (q k^T, g v^T).
void TimesHead(const float* a, bool transposeA, int64_t m, int64_t n, const RowMat& b, RowMat* out) {
  const int64_t rows = transposeA ? n : m, inner = transposeA ? m : n;
  out->resize(rows, b.cols());
  const int cols = static_cast<int>(b.cols());
  if (infer::BlasGemm(transposeA, false, static_cast<int>(rows), cols, static_cast<int>(inner), a, static_cast<int>(n),
                      b.data(), cols, out->data(), cols)) {
    return;
  }
  const Eigen::Map<const RowMat> ma(a, m, n);
  if (transposeA) out->noalias() = ma.transpose() * b;
  else out->noalias() = ma * b;
}

/// A head's dynamic score terms (the dynamic glimpse): score(r, j) gains
/// sum_f coefficients[r F + f] * values[(f m + r) n + j] for m rows, n nodes, F features.
struct DynamicTerms {
  int64_t features = 0;
  const float* coefficients = nullptr;  ///< m x F (this head's)
  const float* values = nullptr;        ///< F x m x n (the mission's)
};

/// One head's attention: p = softmax(q k^T + dynamic + mask) by rows, out = p v. `mask` (m x n,
/// 0 or -inf; may be null) gives exact zeros: Eigen's exp(-inf) is about 3e-39, not 0.
/// Each head's scores stay in the cache: only the probabilities (kept for the backward)
/// go to memory, and the backward reads them once. Unfused, the scores, the
/// probabilities and their gradients each make a pass through memory.
void HeadForward(const RowMat& q, const RowMat& k, const RowMat& v, const float* mask, float* p, RowMat* out,
                 const DynamicTerms& dynamic = {}) {
  const int64_t m = q.rows(), n = k.rows();
  Eigen::Map<RowMat> mp(p, m, n);
  mp.noalias() = q * k.transpose();
  for (int64_t r = 0; r < m; ++r) {
    float* row = p + r * n;
    auto a = Eigen::Map<Eigen::Array<float, 1, Eigen::Dynamic>>(row, n);
    for (int64_t f = 0; f < dynamic.features; ++f) {
      a += dynamic.coefficients[r * dynamic.features + f] *
           Eigen::Map<const Eigen::Array<float, 1, Eigen::Dynamic>>(dynamic.values + (f * m + r) * n, n);
    }
    if (mask) {
      const float* mr = mask + r * n;
      a += Eigen::Map<const Eigen::Array<float, 1, Eigen::Dynamic>>(mr, n);
      a = (a - a.maxCoeff()).exp();
      for (int64_t j = 0; j < n; ++j) row[j] = mr[j] < 0 ? 0.0f : row[j];
    } else {
      a = (a - a.maxCoeff()).exp();
    }
    a /= a.sum();
  }
  TimesHead(p, false, m, n, v, out);
}

/// The gradients of HeadForward's inputs from its output's `g` (`gs`: scratch, m x n).
/// With dynamic terms, `gc` (m x F) receives the coefficients' gradient.
void HeadBackward(const RowMat& q, const RowMat& k, const RowMat& v, const float* p, const RowMat& g, RowMat* gs,
                  RowMat* gq, RowMat* gk, RowMat* gv, const DynamicTerms& dynamic = {}, float* gc = nullptr) {
  const int64_t m = q.rows(), n = k.rows();
  const Eigen::Map<const RowMat> mp(p, m, n);
  TimesHead(p, true, m, n, g, gv);
  gs->noalias() = g * v.transpose();  // d/dp
  for (int64_t r = 0; r < m; ++r) {
    const float dot = gs->row(r).dot(mp.row(r));
    gs->row(r).array() = mp.row(r).array() * (gs->row(r).array() - dot);
    for (int64_t f = 0; f < dynamic.features; ++f) {
      gc[r * dynamic.features + f] =
          gs->row(r).dot(Eigen::Map<const Eigen::Matrix<float, 1, Eigen::Dynamic>>(dynamic.values + (f * m + r) * n, n));
    }
  }
  TimesHead(gs->data(), false, m, n, k, gq);
  TimesHead(gs->data(), true, m, n, q, gk);
}

/// Rows [rows] x cols at `data` with `stride` between rows, copied densely (Eigen's
/// products are about three times slower on rows with gaps; a head is a few KB).
void Gather(const float* data, int64_t rows, int64_t cols, int64_t stride, RowMat* to) {
  *to = StridedMap(data, rows, cols, Eigen::OuterStride<>(stride));
}
void Scatter(const RowMat& from, float* data, int64_t stride) {
  StridedOut(data, from.rows(), from.cols(), Eigen::OuterStride<>(stride)) = from;
}

/// MultiHeadAttention: qkv [B, n, 3D] -> [B, n, D], head h on columns h dk.. of each third.
void AttentionForward(const AttentionArgs& x, int64_t begin, int64_t end) {
  const int64_t n = x.n, d = x.d, heads = x.heads, dk = d / heads;
  RowMat q, k, v, o;
  for (int64_t i = begin; i < end; ++i) {
    const float* base = x.qkv + (i / heads) * n * 3 * d + (i % heads) * dk;
    Gather(base, n, dk, 3 * d, &q);
    Gather(base + d, n, dk, 3 * d, &k);
    Gather(base + 2 * d, n, dk, 3 * d, &v);
    HeadForward(q, k, v, nullptr, x.probabilities + i * n * n, &o);
    Scatter(o, x.out + (i / heads) * n * d + (i % heads) * dk, d);
  }
}

void AttentionBackward(const AttentionArgs& x, int64_t begin, int64_t end) {
  const int64_t n = x.n, d = x.d, heads = x.heads, dk = d / heads;
  RowMat q, k, v, gh, gs(n, n), gq, gk, gv;
  for (int64_t i = begin; i < end; ++i) {
    const int64_t offset = (i / heads) * n * 3 * d + (i % heads) * dk;
    Gather(x.qkv + offset, n, dk, 3 * d, &q);
    Gather(x.qkv + offset + d, n, dk, 3 * d, &k);
    Gather(x.qkv + offset + 2 * d, n, dk, 3 * d, &v);
    Gather(x.grad + (i / heads) * n * d + (i % heads) * dk, n, dk, d, &gh);
    HeadBackward(q, k, v, x.probabilities + i * n * n, gh, &gs, &gq, &gk, &gv);
    Scatter(gq, x.gradQkv + offset, 3 * d);
    Scatter(gk, x.gradQkv + offset + d, 3 * d);
    Scatter(gv, x.gradQkv + offset + 2 * d, 3 * d);
  }
}

/// Glimpse: q [B, T, D], keys and values [B, N, D] (rows with any stride), mask [B, T, N],
/// and optionally (dynamic decoders) coefficients [B, H, T, F] and feature values
/// [B, F, T, N] -> [B, T, D].
void GlimpseForward(const GlimpseArgs& x, int64_t begin, int64_t end) {
  const int64_t t = x.t, n = x.n, d = x.d, heads = x.heads, dk = d / heads, nf = x.features;
  RowMat q, k, v, o;
  for (int64_t i = begin; i < end; ++i) {
    const int64_t m = i / heads, h = i % heads;
    Gather(x.query + m * t * d + h * dk, t, dk, d, &q);
    Gather(x.keys + m * x.keysBatchStride + h * dk, n, dk, x.keysRowStride, &k);
    Gather(x.values + m * x.valuesBatchStride + h * dk, n, dk, x.valuesRowStride, &v);
    const DynamicTerms dyn{nf, nf > 0 ? x.coefficients + i * t * nf : nullptr,
                           nf > 0 ? x.featureValues + m * nf * t * n : nullptr};
    HeadForward(q, k, v, x.mask + m * t * n, x.probabilities + i * t * n, &o, dyn);
    Scatter(o, x.out + m * t * d + h * dk, d);
  }
}

void GlimpseBackward(const GlimpseArgs& x, int64_t begin, int64_t end) {
  const int64_t t = x.t, n = x.n, d = x.d, heads = x.heads, dk = d / heads, nf = x.features;
  RowMat q, k, v, gh, gs(t, n), gqh, gkh, gvh;
  for (int64_t i = begin; i < end; ++i) {
    const int64_t m = i / heads, h = i % heads;
    Gather(x.query + m * t * d + h * dk, t, dk, d, &q);
    Gather(x.keys + m * x.keysBatchStride + h * dk, n, dk, x.keysRowStride, &k);
    Gather(x.values + m * x.valuesBatchStride + h * dk, n, dk, x.valuesRowStride, &v);
    Gather(x.grad + m * t * d + h * dk, t, dk, d, &gh);
    const DynamicTerms dyn{nf, nullptr, nf > 0 ? x.featureValues + m * nf * t * n : nullptr};
    HeadBackward(q, k, v, x.probabilities + i * t * n, gh, &gs, &gqh, &gkh, &gvh, dyn,
                 nf > 0 ? x.gradCoefficients + i * t * nf : nullptr);
    Scatter(gqh, x.gradQuery + m * t * d + h * dk, d);
    Scatter(gkh, x.gradKeys + m * n * d + h * dk, d);
    Scatter(gvh, x.gradValues + m * n * d + h * dk, d);
  }
}

}  // namespace

const BmmKernels& Kernels() {
  static const BmmKernels kernels{Multiply, AttentionForward, AttentionBackward, GlimpseForward, GlimpseBackward};
  return kernels;
}

}  // namespace mrta::train::MRTA_ISA_NAMESPACE
