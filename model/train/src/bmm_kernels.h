// Between the trainer's autograd functions (bmm.cpp, compiled once, with LibTorch) and
// their Eigen kernels (bmm_kernels.cpp, compiled once per instruction-set variant into
// namespace isa_<variant>, its every other symbol local: model/CMakeLists.txt,
// docs/model.md "Instruction sets"). Neither a LibTorch nor an Eigen type crosses this
// interface: plain pointers into contiguous tensors, and ranges of the batch that
// bmm.cpp's at::parallel_for hands each thread.
#pragma once

#include <cstdint>
#include <vector>

namespace mrta::train {

/// The matrices of one operand of a batched product, [..., rows, cols]: each densely
/// packed, row- or column-major (transposed already, if the product wants that), the
/// batch dimensions with any strides.
struct BatchOperand {
  const float* data = nullptr;
  int64_t rows = 0, cols = 0;
  bool rowMajor = true;
  std::vector<int64_t> batchSizes, batchStrides;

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

/// MultiHeadAttention over B instances of n nodes and H heads of D / H dimensions.
struct AttentionArgs {
  const float* qkv = nullptr;      ///< [B, n, 3D]: Q (already scaled), K and V side by side
  float* probabilities = nullptr;  ///< [B, H, n, n]: written by the forward, read by the backward
  float* out = nullptr;            ///< forward: [B, n, D]
  const float* grad = nullptr;     ///< backward: the output's gradient, [B, n, D]
  float* gradQkv = nullptr;        ///< backward: [B, n, 3D]
  int64_t n = 0, d = 0, heads = 0;
};

/// The glimpse of B missions' T decisions over N nodes, H heads of D / H dimensions.
struct GlimpseArgs {
  const float* query = nullptr;  ///< [B, T, D], already scaled
  const float* keys = nullptr;   ///< [B, N, D], rows keysRowStride apart, missions keysBatchStride
  const float* values = nullptr; ///< [B, N, D], likewise
  int64_t keysBatchStride = 0, keysRowStride = 0, valuesBatchStride = 0, valuesRowStride = 0;
  const float* mask = nullptr;          ///< [B, T, N]: 0 or -inf
  int64_t features = 0;                 ///< F: dynamic score terms, or 0
  const float* coefficients = nullptr;  ///< forward, F > 0: [B, H, T, F]
  const float* featureValues = nullptr; ///< F > 0: [B, F, T, N]
  float* probabilities = nullptr;       ///< [B, H, T, N]: written by the forward, read by the backward
  float* out = nullptr;                 ///< forward: [B, T, D]
  const float* grad = nullptr;          ///< backward: the output's gradient, [B, T, D]
  float* gradQuery = nullptr;           ///< backward: [B, T, D]
  float* gradKeys = nullptr;            ///< backward: [B, N, D], contiguous
  float* gradValues = nullptr;          ///< backward: [B, N, D], contiguous
  float* gradCoefficients = nullptr;    ///< backward, F > 0: [B, H, T, F]
  int64_t t = 0, n = 0, d = 0, heads = 0;
};

/// One variant's kernels. Each computes the items [begin, end) of its batch on the calling
/// thread: matrices for multiply, (instance, head) pairs i = b H + h for the others.
struct BmmKernels {
  /// out + i m n (dense row-major m x n) = a_i b_i, for a m x k and b k x n.
  void (*multiply)(const BatchOperand& a, const BatchOperand& b, float* out, int64_t begin, int64_t end);
  void (*attentionForward)(const AttentionArgs& args, int64_t begin, int64_t end);
  void (*attentionBackward)(const AttentionArgs& args, int64_t begin, int64_t end);
  void (*glimpseForward)(const GlimpseArgs& args, int64_t begin, int64_t end);
  void (*glimpseBackward)(const GlimpseArgs& args, int64_t begin, int64_t end);
};

// Each compiled variant defines its Kernels(); the only symbols its object exports.
namespace isa_generic { const BmmKernels& Kernels(); }
namespace isa_avx2 { const BmmKernels& Kernels(); }
namespace isa_avx512 { const BmmKernels& Kernels(); }
namespace isa_native { const BmmKernels& Kernels(); }

}  // namespace mrta::train
