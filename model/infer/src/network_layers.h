// The encoder's layers on Eigen, for network_kernels.cpp (compiled into each
// instruction-set variant's namespace, like network_blocks_eigen.h): row-major matrices,
// Linear layers stored as torch stores them (weight [out, in], y = W x, Y = X W^T),
// batch normalisation folded to an affine map, one attention layer's weights, and the
// state of an encoding computed in steps (Network::EncodeStep).
#pragma once

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "mrta/infer/blas.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/mission.h"

namespace mrta::infer::MRTA_ISA_NAMESPACE {
namespace {

using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vec = Eigen::VectorXf;
using ConstMap = Eigen::Map<const Mat>;

/// Y = X W^T for row-major X [m, k], W [n, k], Y [m, n]: by the process's OpenBLAS when
/// it may (blas.h; about 1.25 times Eigen's speed for the encoders' [201, 128] x
/// [128, 128..512] products on this machine, with both cores busy), otherwise, and for
/// inner dimensions below 16 (where Eigen is the faster), by Eigen.
void TimesTransposed(const Mat& x, const Mat& w, Mat* y) {
  if (x.cols() != w.cols()) throw std::logic_error("TimesTransposed: inner dimensions differ");  // BLAS would not check
  y->resize(x.rows(), w.rows());
  const int m = static_cast<int>(x.rows()), n = static_cast<int>(w.rows()), k = static_cast<int>(x.cols());
#if defined(__wasm_simd128__)
  return TimesTransposedSimd(x.data(), m, k, w.data(), n, y->data());
#endif
  if (k >= 16 && BlasGemm(false, true, m, n, k, x.data(), k, w.data(), k, y->data(), n)) return;
  y->noalias() = x * w.transpose();
}

/// The rows one step of an encoding computes (Network::EncodeStep): on the web a block of
/// rows (its products' rows are independent sums, so any block gives the same numbers);
/// natively every row, since Eigen's and OpenBLAS's blocking of a product depends on its
/// shape, and the desktop encodes on a worker thread anyway.
#if defined(__wasm_simd128__)
constexpr int kStepRows = 128;
#else
constexpr int kStepRows = 1 << 30;
#endif

struct Linear {
  Mat w;  // [out, in]
  Vec b;  // [out], empty without bias

  /// Y = X W^T (+ b per row).
  Mat Rows(const Mat& x) const {
    Mat y;
    TimesTransposed(x, w, &y);
    if (b.size()) y.rowwise() += b.transpose();
    return y;
  }
  /// Rows [r0, r1) of Rows(x) into those of `y` (sized already): on the web; natively
  /// r0 = 0 and r1 = every row (kStepRows), and y = Rows(x).
  void RowsInto(const Mat& x, int r0, int r1, Mat* y) const {
#if defined(__wasm_simd128__)
    const int k = static_cast<int>(x.cols()), n = static_cast<int>(w.rows());
    TimesTransposedSimd(x.data() + static_cast<size_t>(r0) * k, r1 - r0, k, w.data(), n, y->data() + static_cast<size_t>(r0) * n);
    if (b.size()) y->middleRows(r0, r1 - r0).rowwise() += b.transpose();
#else
    if (r0 != 0 || r1 != x.rows()) throw std::logic_error("Linear::RowsInto: natively every row at once");
    *y = Rows(x);
#endif
  }
};

Linear GetLinear(const WeightFile& wf, const std::string& name, bool bias) {
  const Tensor& w = wf.Get(name + ".weight");
  Linear l;
  l.w = ConstMap(w.data.data(), w.shape[0], w.shape[1]);
  if (bias) l.b = Eigen::Map<const Vec>(wf.Get(name + ".bias").data.data(), w.shape[0]);
  return l;
}

/// Batch normalisation with running statistics, folded to y = x * scale + shift.
struct Norm {
  Eigen::RowVectorXf scale, shift;
  template <class Rows>
  void Apply(Rows* x) const {
    x->array().rowwise() *= scale.array();
    x->rowwise() += shift;
  }
};

Norm GetNorm(const WeightFile& wf, const std::string& name) {
  constexpr float kEps = 1e-5f;  // torch::nn::BatchNorm1d's default
  const int64_t d = wf.Get(name + ".weight").shape[0];
  auto row = [&](const char* part) {
    return Eigen::Map<const Eigen::RowVectorXf>(wf.Get(name + part).data.data(), d);
  };
  Norm n;
  n.scale = row(".weight").array() / (row(".running_var").array() + kEps).sqrt();
  n.shift = row(".bias").array() - row(".running_mean").array() * n.scale.array();
  return n;
}

struct AttentionLayer {
  Linear wq, wk, wv, wo, ff1, ff2;
  Norm bn1, bn2;
};

/// Rows [r0, r1) of out = BN(residual + layer(in)), as kStepRows blocks compute them.
void ResidualNorm(const Linear& layer, const Mat& in, const Mat& residual, const Norm& bn, int r0, int r1, Mat* out) {
  layer.RowsInto(in, r0, r1, out);
  auto rows = out->middleRows(r0, r1 - r0);
  rows = residual.middleRows(r0, r1 - r0) + rows;
  bn.Apply(&rows);
}

/// An encoding under way (BeginEncode, then EncodeStep until done): what is encoded, the
/// embeddings so far and the step it is at. Each step is one piece of the encoder, in the
/// order Encode computes them, so the result is Encode's bit for bit.
struct EncoderRun {
  enum class Part {
    kInput,        // the input embedding (the CAM's whole encoder; on the web all of it
                   // but the last product)
    kEmbed,        // the web's CAM: that product, W_f of the task rows
    kProject,      // an attention layer's Q, K, V
    kHead,         // one head of it
    kFeedForward,  // W_o, the residual and BN, FF1
    kOutput,       // FF2, the residual and BN
    kPrecompute,   // the decoder's fixed query (natively: everything of the decoder's)
    kKeys,         // the web's: its glimpse keys, logit keys, values and context rows
    kLogitKeys,
    kValues,
    kContext,
    kDone,         // no encoding under way
  };
  Part part = Part::kDone;
  const sim::Problem* problem = nullptr;      // the mission's (not owned; outlives the run)
  bool dynamic = false;                       // only the tasks known are encoded:
  std::unique_ptr<const sim::Problem> known;  //   they alone, as a problem of their own
  std::vector<int> rows;                      //   and the node of each of its tasks
  int knownVersion = -1;                      // dynamic: the Mission::KnownVersion encoded
  int layer = 0, head = 0, row = 0;          // the step's layer, head and first row
  Mat h, q, k, v, cat, x, hidden;             // embeddings and the layer's intermediates
  std::vector<float> ht;                      // the web's precomputation: h^T, padded
};

/// Row-wise softmax in place.
void SoftmaxRows(Mat* a) {
  for (Eigen::Index i = 0; i < a->rows(); ++i) {
    auto row = a->row(i);
    row.array() -= row.maxCoeff();
    row = row.array().exp().matrix();
    row /= row.sum();
  }
}

}  // namespace
}  // namespace mrta::infer::MRTA_ISA_NAMESPACE
