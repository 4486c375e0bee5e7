// Compiled with OpenMP (model/CMakeLists.txt): at::parallel_for is inlined from LibTorch's
// headers and, without it, runs on the calling thread only. Eigen itself stays serial.
#define EIGEN_DONT_PARALLELIZE
#include "bmm.h"

#include <ATen/Parallel.h>
#include <Eigen/Dense>

#include <utility>
#include <vector>

namespace mrta::train {

namespace {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ColMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
using RowMap = Eigen::Map<const RowMat, 0, Eigen::OuterStride<>>;
using ColMap = Eigen::Map<const ColMat, 0, Eigen::OuterStride<>>;

/// Whether the matrices of x [..., rows, cols] are each densely packed, row- or
/// column-major. Eigen's products run at about a third of their speed on matrices with
/// gaps between rows, such as one head's columns of a [B, n, H dk] tensor, so those are
/// copied first (a pass over the operand, not over the product).
bool RowMajorDense(const torch::Tensor& x) {
  const int64_t r = x.size(-2), c = x.size(-1);
  return (c == 1 || x.stride(-1) == 1) && (r == 1 || x.stride(-2) == c);
}
bool ColMajorDense(const torch::Tensor& x) {
  const int64_t r = x.size(-2), c = x.size(-1);
  return (r == 1 || x.stride(-2) == 1) && (c == 1 || x.stride(-1) == r);
}
torch::Tensor Dense(const torch::Tensor& x) { return RowMajorDense(x) || ColMajorDense(x) ? x : x.contiguous(); }

/// One operand (Dense()): the matrices of a [..., rows, cols] tensor, optionally
/// transposed; the batch dimensions may have any strides.
struct Operand {
  const float* data = nullptr;
  int64_t rows = 0, cols = 0;
  bool rowMajor = true;
  std::vector<int64_t> batchSizes, batchStrides;

  Operand(const torch::Tensor& x, bool transpose) {
    const int64_t d = x.dim();
    data = x.data_ptr<float>();
    rows = x.size(d - 2);
    cols = x.size(d - 1);
    rowMajor = RowMajorDense(x);
    TORCH_CHECK(rowMajor || ColMajorDense(x), "BatchedMatmul: operand not dense");
    for (int64_t i = 0; i < d - 2; ++i) {
      batchSizes.push_back(x.size(i));
      batchStrides.push_back(x.stride(i));
    }
    if (transpose) {
      std::swap(rows, cols);
      rowMajor = !rowMajor;
    }
  }
  bool RowMajor() const { return rowMajor; }
  /// The first element of matrix `index` of the flattened batch.
  const float* Matrix(int64_t index) const {
    int64_t offset = 0;
    for (int64_t i = static_cast<int64_t>(batchSizes.size()) - 1; i >= 0; --i) {
      offset += (index % batchSizes[i]) * batchStrides[i];
      index /= batchSizes[i];
    }
    return data + offset;
  }
};

template <class MapA, class MapB>
void Multiply(const Operand& a, const Operand& b, float* out, int64_t count) {
  const int64_t m = a.rows, k = a.cols, n = b.cols;
  const int64_t strideA = a.RowMajor() ? k : m, strideB = b.RowMajor() ? n : k;
  at::parallel_for(0, count, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const MapA ma(a.Matrix(i), m, k, Eigen::OuterStride<>(strideA));
      const MapB mb(b.Matrix(i), k, n, Eigen::OuterStride<>(strideB));
      Eigen::Map<RowMat> mo(out + i * m * n, m, n);
      mo.noalias() = ma * mb;
    }
  });
}

/// op(a) x op(b) for Dense() float32 CPU tensors of equal batch dimensions, contiguous output.
torch::Tensor Product(const torch::Tensor& a, bool transposeA, const torch::Tensor& b, bool transposeB) {
  const Operand oa(a, transposeA), ob(b, transposeB);
  TORCH_CHECK(oa.cols == ob.rows, "BatchedMatmul: inner dimensions ", oa.cols, " and ", ob.rows, " differ");
  std::vector<int64_t> shape = oa.batchSizes;
  shape.push_back(oa.rows);
  shape.push_back(ob.cols);
  torch::Tensor out = torch::empty(shape, a.options().memory_format(at::MemoryFormat::Contiguous));
  int64_t count = 1;
  for (int64_t s : oa.batchSizes) count *= s;
  if (out.numel() == 0) return out;
  if (oa.cols == 0) return out.zero_();
  float* o = out.data_ptr<float>();
  if (oa.RowMajor() && ob.RowMajor()) Multiply<RowMap, RowMap>(oa, ob, o, count);
  else if (oa.RowMajor()) Multiply<RowMap, ColMap>(oa, ob, o, count);
  else if (ob.RowMajor()) Multiply<ColMap, RowMap>(oa, ob, o, count);
  else Multiply<ColMap, ColMap>(oa, ob, o, count);
  return out;
}

struct BatchedMatmulFunction : torch::autograd::Function<BatchedMatmulFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& a, const torch::Tensor& b) {
    const torch::Tensor da = Dense(a), db = Dense(b);
    ctx->save_for_backward({da, db});
    return Product(da, false, db, false);
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& a = saved[0];
    const torch::Tensor& b = saved[1];
    const torch::Tensor g = Dense(grads[0]);  // [..., m, n]
    torch::Tensor ga, gb;
    if (ctx->needs_input_grad(0)) ga = Product(g, false, b, true);  // [..., m, n] x [..., n, k]
    if (ctx->needs_input_grad(1)) gb = Product(a, true, g, false);  // [..., k, m] x [..., m, n]
    return {ga, gb};
  }
};

/// softmax(q k^T) v per (instance, head), q, k, v [B, H, n, dk]; q carries the 1/sqrt(dk).
/// Each head's n x n scores stay in the cache: the forward writes only the probabilities
/// (kept for the backward), the backward reads them once. Unfused, the scores, the
/// probabilities and their gradients each make a pass through memory (about 130 MB a
/// layer for an AM batch).
struct AttentionFunction : torch::autograd::Function<AttentionFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& q, const torch::Tensor& k,
                               const torch::Tensor& v) {
    const torch::Tensor qc = q.contiguous(), kc = k.contiguous(), vc = v.contiguous();
    const int64_t heads = qc.size(0) * qc.size(1), n = qc.size(2), dk = qc.size(3), dv = vc.size(3);
    torch::Tensor p = torch::empty({qc.size(0), qc.size(1), n, n}, qc.options());
    torch::Tensor out = torch::empty({qc.size(0), qc.size(1), n, dv}, qc.options());
    const float *pq = qc.data_ptr<float>(), *pk = kc.data_ptr<float>(), *pv = vc.data_ptr<float>();
    float *pp = p.data_ptr<float>(), *po = out.data_ptr<float>();
    at::parallel_for(0, heads, 1, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        const Eigen::Map<const RowMat> mq(pq + i * n * dk, n, dk), mk(pk + i * n * dk, n, dk), mv(pv + i * n * dv, n, dv);
        Eigen::Map<RowMat> mp(pp + i * n * n, n, n);
        mp.noalias() = mq * mk.transpose();
        for (int64_t r = 0; r < n; ++r) {
          auto row = mp.row(r).array();
          row = (row - row.maxCoeff()).exp();
          row /= row.sum();
        }
        Eigen::Map<RowMat>(po + i * n * dv, n, dv).noalias() = mp * mv;
      }
    });
    ctx->save_for_backward({qc, kc, vc, p});
    return out;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &qc = saved[0], &kc = saved[1], &vc = saved[2], &p = saved[3];
    const torch::Tensor g = grads[0].contiguous();
    const int64_t heads = qc.size(0) * qc.size(1), n = qc.size(2), dk = qc.size(3), dv = vc.size(3);
    torch::Tensor gq = torch::empty_like(qc), gk = torch::empty_like(kc), gv = torch::empty_like(vc);
    const float *pq = qc.data_ptr<float>(), *pk = kc.data_ptr<float>(), *pv = vc.data_ptr<float>();
    const float *pp = p.data_ptr<float>(), *pg = g.data_ptr<float>();
    float *gqp = gq.data_ptr<float>(), *gkp = gk.data_ptr<float>(), *gvp = gv.data_ptr<float>();
    at::parallel_for(0, heads, 1, [&](int64_t begin, int64_t end) {
      RowMat gs(n, n);  // per thread: the scores' gradient of one head
      for (int64_t i = begin; i < end; ++i) {
        const Eigen::Map<const RowMat> mq(pq + i * n * dk, n, dk), mk(pk + i * n * dk, n, dk), mv(pv + i * n * dv, n, dv);
        const Eigen::Map<const RowMat> mp(pp + i * n * n, n, n), mg(pg + i * n * dv, n, dv);
        Eigen::Map<RowMat>(gvp + i * n * dv, n, dv).noalias() = mp.transpose() * mg;
        gs.noalias() = mg * mv.transpose();  // d/dp
        for (int64_t r = 0; r < n; ++r) {
          const float dot = gs.row(r).dot(mp.row(r));
          gs.row(r).array() = mp.row(r).array() * (gs.row(r).array() - dot);
        }
        Eigen::Map<RowMat>(gqp + i * n * dk, n, dk).noalias() = gs * mk;
        Eigen::Map<RowMat>(gkp + i * n * dk, n, dk).noalias() = gs.transpose() * mq;
      }
    });
    return {gq, gk, gv};
  }
};

}  // namespace

torch::Tensor Attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v) {
  const bool supported = q.dim() == 4 && k.dim() == 4 && v.dim() == 4 && q.sizes() == k.sizes() &&
                         v.sizes().slice(0, 3) == q.sizes().slice(0, 3) && q.scalar_type() == torch::kFloat32 &&
                         k.scalar_type() == torch::kFloat32 && v.scalar_type() == torch::kFloat32 && q.device().is_cpu();
  if (!supported) return torch::matmul(torch::softmax(torch::matmul(q, k.transpose(-2, -1)), -1), v);
  return AttentionFunction::apply(q, k, v);
}

torch::Tensor BatchedMatmul(const torch::Tensor& a, const torch::Tensor& b) {
  const bool supported = a.dim() >= 3 && a.dim() == b.dim() && a.scalar_type() == torch::kFloat32 &&
                         b.scalar_type() == torch::kFloat32 && a.device().is_cpu() && b.device().is_cpu() &&
                         a.sizes().slice(0, a.dim() - 2) == b.sizes().slice(0, b.dim() - 2) &&
                         a.size(-1) == b.size(-2);
  if (!supported) return torch::matmul(a, b);
  return BatchedMatmulFunction::apply(a, b);
}

}  // namespace mrta::train
