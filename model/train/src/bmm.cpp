// Compiled with OpenMP (model/CMakeLists.txt): at::parallel_for is inlined from LibTorch's
// headers and, without it, runs on the calling thread only. The Eigen kernels each thread
// runs are bmm_kernels.cpp, in the instruction-set variant this process runs (isa.h).
#include "bmm.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bmm_kernels.h"
#include "mrta/infer/isa.h"

namespace mrta::train {

namespace {

/// The kernels of infer::ActiveIsa(), among those this build compiled (MRTA_HAS_ISA_*).
const BmmKernels& Kernels() {
  static const BmmKernels* const kernels = []() -> const BmmKernels* {
    switch (infer::ActiveIsa()) {
#if defined(MRTA_HAS_ISA_GENERIC)
      case infer::Isa::kGeneric: return &isa_generic::Kernels();
#endif
#if defined(MRTA_HAS_ISA_AVX2)
      case infer::Isa::kAvx2: return &isa_avx2::Kernels();
#endif
#if defined(MRTA_HAS_ISA_AVX512)
      case infer::Isa::kAvx512: return &isa_avx512::Kernels();
#endif
#if defined(MRTA_HAS_ISA_NATIVE)
      case infer::Isa::kNative: return &isa_native::Kernels();
#endif
      default: throw std::logic_error(std::string("no batched-product kernels for the variant ") +
                                      infer::IsaName(infer::ActiveIsa()));
    }
  }();
  return *kernels;
}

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
BatchOperand MakeOperand(const torch::Tensor& x, bool transpose) {
  BatchOperand o;
  const int64_t d = x.dim();
  o.data = x.data_ptr<float>();
  o.rows = x.size(d - 2);
  o.cols = x.size(d - 1);
  o.rowMajor = RowMajorDense(x);
  TORCH_CHECK(o.rowMajor || ColMajorDense(x), "BatchedMatmul: operand not dense");
  for (int64_t i = 0; i < d - 2; ++i) {
    o.batchSizes.push_back(x.size(i));
    o.batchStrides.push_back(x.stride(i));
  }
  if (transpose) {
    std::swap(o.rows, o.cols);
    o.rowMajor = !o.rowMajor;
  }
  return o;
}

/// op(a) x op(b) for Dense() float32 CPU tensors of equal batch dimensions, contiguous output.
torch::Tensor Product(const torch::Tensor& a, bool transposeA, const torch::Tensor& b, bool transposeB) {
  const BatchOperand oa = MakeOperand(a, transposeA), ob = MakeOperand(b, transposeB);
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
  const BmmKernels& kernels = Kernels();
  at::parallel_for(0, count, 1, [&](int64_t begin, int64_t end) { kernels.multiply(oa, ob, o, begin, end); });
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

/// MultiHeadAttention: qkv [B, n, 3D] -> [B, n, D], head h on columns h dk.. of each third.
struct MultiHeadAttentionFunction : torch::autograd::Function<MultiHeadAttentionFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& qkv, int64_t heads) {
    const torch::Tensor x = qkv.contiguous();
    const int64_t b = x.size(0), n = x.size(1), d = x.size(2) / 3;
    torch::Tensor p = torch::empty({b, heads, n, n}, x.options());
    torch::Tensor out = torch::empty({b, n, d}, x.options());
    AttentionArgs args;
    args.qkv = x.data_ptr<float>();
    args.probabilities = p.data_ptr<float>();
    args.out = out.data_ptr<float>();
    args.n = n, args.d = d, args.heads = heads;
    const BmmKernels& kernels = Kernels();
    at::parallel_for(0, b * heads, 1, [&](int64_t begin, int64_t end) { kernels.attentionForward(args, begin, end); });
    ctx->save_for_backward({x, p});
    ctx->saved_data["heads"] = heads;
    return out;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &p = saved[1];
    const int64_t heads = ctx->saved_data["heads"].toInt();
    const int64_t b = x.size(0), n = x.size(1), d = x.size(2) / 3;
    const torch::Tensor g = grads[0].contiguous();
    torch::Tensor gx = torch::empty_like(x);
    AttentionArgs args;
    args.qkv = x.data_ptr<float>();
    args.probabilities = p.data_ptr<float>();
    args.grad = g.data_ptr<float>();
    args.gradQkv = gx.data_ptr<float>();
    args.n = n, args.d = d, args.heads = heads;
    const BmmKernels& kernels = Kernels();
    at::parallel_for(0, b * heads, 1, [&](int64_t begin, int64_t end) { kernels.attentionBackward(args, begin, end); });
    return {gx, torch::Tensor()};
  }
};

/// A glimpse's query, keys and values and its shape: q [B, T, D] contiguous, keys and
/// values [B, N, D] with rows of any stride.
GlimpseArgs Strides(const torch::Tensor& q, const torch::Tensor& keys, const torch::Tensor& values, int64_t heads) {
  GlimpseArgs args;
  args.query = q.data_ptr<float>();
  args.keys = keys.data_ptr<float>();
  args.values = values.data_ptr<float>();
  args.keysBatchStride = keys.stride(0), args.keysRowStride = keys.stride(1);
  args.valuesBatchStride = values.stride(0), args.valuesRowStride = values.stride(1);
  args.t = q.size(1), args.n = keys.size(1), args.d = q.size(2), args.heads = heads;
  return args;
}

/// Glimpse: q [B, T, D], keys and values [B, N, D] (rows with any stride), mask [B, T, N],
/// and optionally (dynamic decoders; else empty tensors) coefficients [B, H, T, F] and
/// feature values [B, F, T, N] -> [B, T, D].
struct GlimpseFunction : torch::autograd::Function<GlimpseFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& query, const torch::Tensor& keys,
                               const torch::Tensor& values, const torch::Tensor& mask, const torch::Tensor& coefficients,
                               const torch::Tensor& features, int64_t heads) {
    const torch::Tensor qc = query.contiguous(), mc = mask.contiguous();
    const torch::Tensor kc = keys.stride(2) == 1 ? keys : keys.contiguous();
    const torch::Tensor vc = values.stride(2) == 1 ? values : values.contiguous();
    const torch::Tensor cc = coefficients.contiguous(), fc = features.contiguous();
    const int64_t b = qc.size(0), t = qc.size(1), d = qc.size(2), n = kc.size(1);
    const int64_t nf = cc.numel() > 0 ? cc.size(3) : 0;
    torch::Tensor p = torch::empty({b, heads, t, n}, qc.options());
    torch::Tensor out = torch::empty({b, t, d}, qc.options());
    GlimpseArgs args = Strides(qc, kc, vc, heads);
    args.mask = mc.data_ptr<float>();
    args.features = nf;
    args.coefficients = nf > 0 ? cc.data_ptr<float>() : nullptr;
    args.featureValues = nf > 0 ? fc.data_ptr<float>() : nullptr;
    args.probabilities = p.data_ptr<float>();
    args.out = out.data_ptr<float>();
    const BmmKernels& kernels = Kernels();
    at::parallel_for(0, b * heads, 1, [&](int64_t begin, int64_t end) { kernels.glimpseForward(args, begin, end); });
    ctx->save_for_backward({qc, kc, vc, p, fc});
    ctx->saved_data["heads"] = heads;
    ctx->saved_data["features"] = nf;
    return out;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &qc = saved[0], &kc = saved[1], &vc = saved[2], &p = saved[3], &fc = saved[4];
    const int64_t heads = ctx->saved_data["heads"].toInt(), nf = ctx->saved_data["features"].toInt();
    const int64_t b = qc.size(0), t = qc.size(1), d = qc.size(2), n = kc.size(1);
    const torch::Tensor g = grads[0].contiguous();
    torch::Tensor gq = torch::empty_like(qc), gk = torch::empty({b, n, d}, qc.options()), gv = torch::empty({b, n, d}, qc.options());
    torch::Tensor gc = nf > 0 ? torch::empty({b, heads, t, nf}, qc.options()) : torch::Tensor();
    GlimpseArgs args = Strides(qc, kc, vc, heads);
    args.features = nf;
    args.featureValues = nf > 0 ? fc.data_ptr<float>() : nullptr;
    args.probabilities = p.data_ptr<float>();
    args.grad = g.data_ptr<float>();
    args.gradQuery = gq.data_ptr<float>();
    args.gradKeys = gk.data_ptr<float>();
    args.gradValues = gv.data_ptr<float>();
    args.gradCoefficients = nf > 0 ? gc.data_ptr<float>() : nullptr;
    const BmmKernels& kernels = Kernels();
    at::parallel_for(0, b * heads, 1, [&](int64_t begin, int64_t end) { kernels.glimpseBackward(args, begin, end); });
    return {gq, gk, gv, torch::Tensor(), gc, torch::Tensor(), torch::Tensor()};
  }
};

/// How many row blocks ForRowBlocks cuts `rows` into: one per thread, of at least 64 rows.
int64_t RowBlocks(int64_t rows) { return std::max<int64_t>(1, std::min<int64_t>(at::get_num_threads(), rows / 64)); }
/// Splits [0, rows) into RowBlocks(rows) blocks over the threads; calls body(block, begin,
/// end). The blocks depend only on `rows` and the thread count, so results are reproducible.
template <class Body>
void ForRowBlocks(int64_t rows, const Body& body) {
  const int64_t blocks = RowBlocks(rows);
  at::parallel_for(0, blocks, 1, [&](int64_t begin, int64_t end) {
    // Grad mode is per thread, and on at::parallel_for's workers it is on: the blocks'
    // out= products, on tensors that require grad, would refuse to run.
    const at::NoGradGuard noGrad;
    for (int64_t i = begin; i < end; ++i) body(i, rows * i / blocks, rows * (i + 1) / blocks);
  });
}

/// x [M, K] (contiguous) W^T [K, N] (+ bias), optionally through ReLU -> [M, N], by row blocks.
torch::Tensor LinearRows(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias, bool relu) {
  const int64_t m = x.size(0);
  torch::Tensor y = torch::empty({m, weight.size(0)}, x.options());
  const torch::Tensor wt = weight.t();
  ForRowBlocks(m, [&](int64_t, int64_t begin, int64_t end) {
    torch::Tensor yb = y.narrow(0, begin, end - begin);
    if (bias.defined()) {
      at::addmm_out(yb, bias, x.narrow(0, begin, end - begin), wt);
    } else {
      at::mm_out(yb, x.narrow(0, begin, end - begin), wt);
    }
    if (relu) yb.clamp_min_(0.0);
  });
  return y;
}

struct LinearFunction : torch::autograd::Function<LinearFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias, bool relu) {
    const int64_t k = x.size(-1), n = weight.size(0);
    const torch::Tensor x2 = x.reshape({-1, k}).contiguous(), w = weight.contiguous();
    const torch::Tensor y = LinearRows(x2, w, bias.numel() > 0 ? bias : torch::Tensor(), relu);
    // With ReLU, the output tells where the gradient passes (y > 0).
    ctx->save_for_backward(relu ? torch::autograd::variable_list{x2, w, y} : torch::autograd::variable_list{x2, w});
    ctx->saved_data["bias"] = bias.numel() > 0;
    ctx->saved_data["shape"] = x.sizes().vec();
    std::vector<int64_t> shape(x.sizes().begin(), x.sizes().end());
    shape.back() = n;
    return y.view(shape);
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &w = saved[1];
    const int64_t m = x.size(0), k = x.size(1), n = w.size(0);
    torch::Tensor g = grads[0].reshape({m, n}).contiguous();
    if (saved.size() == 3) {
      // ReLU's backward, by the same row blocks: the gradient where the output is positive.
      const torch::Tensor passed = torch::empty_like(g);
      ForRowBlocks(m, [&](int64_t, int64_t begin, int64_t end) {
        torch::Tensor block = passed.narrow(0, begin, end - begin);
        at::threshold_backward_out(block, g.narrow(0, begin, end - begin), saved[2].narrow(0, begin, end - begin), 0.0);
      });
      g = passed;
    }
    torch::Tensor gx, gw, gb;
    if (ctx->needs_input_grad(0)) {
      gx = torch::empty({m, k}, x.options());
      ForRowBlocks(m, [&](int64_t, int64_t begin, int64_t end) {
        torch::Tensor block = gx.narrow(0, begin, end - begin);
        at::mm_out(block, g.narrow(0, begin, end - begin), w);
      });
      gx = gx.view(ctx->saved_data["shape"].toIntVector());
    }
    if (ctx->needs_input_grad(1)) {
      // g^T x summed over the rows: one partial product per block, then their sum.
      const int64_t blocks = RowBlocks(m);
      torch::Tensor partial = torch::empty({blocks, n, k}, x.options());
      ForRowBlocks(m, [&](int64_t i, int64_t begin, int64_t end) {
        torch::Tensor block = partial[i];
        at::mm_out(block, g.narrow(0, begin, end - begin).t(), x.narrow(0, begin, end - begin));
      });
      gw = blocks == 1 ? partial[0] : partial.sum(0);
    }
    if (ctx->saved_data["bias"].toBool() && ctx->needs_input_grad(2)) gb = g.sum(0);
    return {gx, gw, gb, torch::Tensor()};
  }
};

/// Linear's checks; false: torch's own functions.
bool ParallelLinearSupported(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  return x.dim() >= 2 && x.scalar_type() == torch::kFloat32 && weight.scalar_type() == torch::kFloat32 &&
         x.device().is_cpu() && weight.dim() == 2 && x.size(-1) == weight.size(1) &&
         (!bias.defined() || (bias.dim() == 1 && bias.size(0) == weight.size(0))) &&
         x.numel() / std::max<int64_t>(1, x.size(-1)) >= kParallelLinearRows;
}

/// Linear, through ReLU when `relu`.
torch::Tensor LinearMaybeRelu(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias, bool relu) {
  if (!ParallelLinearSupported(x, weight, bias)) {
    const torch::Tensor y = torch::nn::functional::linear(x, weight, bias);
    return relu ? torch::relu(y) : y;
  }
  // An undefined input cannot pass through an autograd Function: no bias is an empty one.
  return LinearFunction::apply(x, weight, bias.defined() ? bias : torch::empty({0}, x.options()), relu);
}

}  // namespace

torch::Tensor Linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  return LinearMaybeRelu(x, weight, bias, false);
}

torch::Tensor LinearRelu(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  return LinearMaybeRelu(x, weight, bias, true);
}

torch::Tensor MultiHeadAttention(const torch::Tensor& qkv, int64_t heads) {
  TORCH_CHECK(qkv.dim() == 3 && qkv.size(2) % (3 * heads) == 0, "MultiHeadAttention: qkv [B, n, 3D] with D a multiple of ",
              heads, " heads, not ", qkv.sizes());
  if (qkv.scalar_type() != torch::kFloat32 || !qkv.device().is_cpu()) {
    const int64_t b = qkv.size(0), n = qkv.size(1), d = qkv.size(2) / 3;
    auto split = [&](const torch::Tensor& x) { return x.view({b, n, heads, d / heads}).transpose(1, 2); };
    const std::vector<torch::Tensor> c = qkv.chunk(3, -1);
    return torch::matmul(torch::softmax(torch::matmul(split(c[0]), split(c[1]).transpose(-2, -1)), -1), split(c[2]))
        .transpose(1, 2)
        .reshape({b, n, d});
  }
  return MultiHeadAttentionFunction::apply(qkv, heads);
}

torch::Tensor Glimpse(const torch::Tensor& query, const torch::Tensor& keys, const torch::Tensor& values,
                      const torch::Tensor& mask, int64_t heads, const torch::Tensor& coefficients,
                      const torch::Tensor& features) {
  TORCH_CHECK(query.dim() == 3 && keys.dim() == 3 && values.sizes() == keys.sizes() && query.size(2) == keys.size(2) &&
                  query.size(0) == keys.size(0) && query.size(2) % heads == 0 && mask.dim() == 3 &&
                  mask.size(0) == query.size(0) && mask.size(1) == query.size(1) && mask.size(2) == keys.size(1),
              "Glimpse: query [B, T, D], keys and values [B, N, D], mask [B, T, N], not ", query.sizes(), ", ",
              keys.sizes(), ", ", values.sizes(), ", ", mask.sizes());
  const int64_t b = query.size(0), t = query.size(1), n = keys.size(1), d = query.size(2), dk = d / heads;
  const bool dynamic = coefficients.defined();
  if (dynamic) {
    TORCH_CHECK(features.defined() && coefficients.dim() == 4 && coefficients.size(0) == b &&
                    coefficients.size(1) == heads && coefficients.size(2) == t && features.dim() == 4 &&
                    features.size(0) == b && features.size(1) == coefficients.size(3) && features.size(2) == t &&
                    features.size(3) == n,
                "Glimpse: coefficients [B, H, T, F] and features [B, F, T, N], not ", coefficients.sizes(), ", ",
                features.sizes());
  }
  const bool supported = query.scalar_type() == torch::kFloat32 && keys.scalar_type() == torch::kFloat32 &&
                         values.scalar_type() == torch::kFloat32 && mask.scalar_type() == torch::kFloat32 &&
                         query.device().is_cpu() &&
                         (!dynamic || (coefficients.scalar_type() == torch::kFloat32 &&
                                       features.scalar_type() == torch::kFloat32 && !features.requires_grad()));
  if (!supported) {
    const torch::Tensor qh = query.view({b, t, heads, dk}).transpose(1, 2);
    const torch::Tensor kh = keys.reshape({b, n, heads, dk}).permute({0, 2, 3, 1});
    const torch::Tensor vh = values.reshape({b, n, heads, dk}).transpose(1, 2);
    torch::Tensor scores = torch::matmul(qh, kh) + mask.unsqueeze(1);
    if (dynamic) scores = scores + torch::einsum("bhtf,bftn->bhtn", {coefficients, features});
    return torch::matmul(torch::softmax(scores, -1), vh).transpose(1, 2).reshape({b, t, d});
  }
  const torch::Tensor none = torch::empty({0}, query.options());
  return GlimpseFunction::apply(query, keys, values, mask, dynamic ? coefficients : none, dynamic ? features : none,
                                heads);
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
