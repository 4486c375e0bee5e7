// LibTorch building blocks of the networks: the batched products, the fused attentions
// (encoder and glimpse; their head products by Eigen and by OpenBLAS) and the row-parallel
// linear layer against torch::matmul, softmax and linear (values and gradients, for every
// layout the networks pass them), infer::BlasGemm, and Kool's initialisation.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "bmm.h"
#include "mrta/infer/blas.h"
#include "mrta/infer/config.h"
#include "nets.h"

namespace mrta {
namespace {

using train::BatchedMatmul;

/// max |x - y| / (1 + max |y|)
double RelativeError(const torch::Tensor& x, const torch::Tensor& y) {
  return (x - y).abs().max().item<double>() / (1.0 + y.abs().max().item<double>());
}

struct Case {
  const char* name;
  std::function<std::pair<torch::Tensor, torch::Tensor>()> make;  // leaves with grad
};

std::vector<Case> Cases() {
  auto leaf = [](torch::Tensor t) { return t.detach().requires_grad_(true); };
  return {
      {"contiguous 3-d", [=] { return std::make_pair(leaf(torch::randn({4, 7, 5})), leaf(torch::randn({4, 5, 6}))); }},
      {"b transposed (q k^T)",
       [=] { return std::make_pair(leaf(torch::randn({3, 9, 4})), leaf(torch::randn({3, 8, 4})).transpose(1, 2)); }},
      {"a transposed", [=] { return std::make_pair(leaf(torch::randn({2, 5, 6})).transpose(1, 2), leaf(torch::randn({2, 5, 3}))); }},
      {"heads split from [B, n, H dk] (encoder)",
       [=] {
         auto split = [](torch::Tensor x) { return x.view({2, 11, 4, 3}).transpose(1, 2); };
         torch::Tensor q = leaf(torch::randn({2, 11, 12})), k = leaf(torch::randn({2, 11, 12}));
         return std::make_pair(split(q), split(k).transpose(-2, -1));
       }},
      {"decoder permutes [B, H, T, dk] x [B, H, dk, N]",
       [=] {
         torch::Tensor q = leaf(torch::randn({3, 6, 4, 2})), k = leaf(torch::randn({3, 10, 4, 2}));
         return std::make_pair(q.permute({0, 2, 1, 3}), k.permute({0, 2, 3, 1}));
       }},
      {"one row, strided", [=] { return std::make_pair(leaf(torch::randn({5, 3, 1})).transpose(1, 2), leaf(torch::randn({5, 3, 7}))); }},
      {"neither unit stride (copied)",
       [=] { return std::make_pair(leaf(torch::randn({2, 8, 10})).index({torch::indexing::Slice(), torch::indexing::Slice(0, 8, 2), torch::indexing::Slice(0, 10, 2)}),
                                   leaf(torch::randn({2, 5, 3}))); }},
  };
}

TEST(BatchedMatmul, EqualsTorchMatmulInValueAndGradient) {
  torch::manual_seed(5);
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    auto [a, b] = c.make();
    const torch::Tensor want = torch::matmul(a, b);
    const torch::Tensor weights = torch::randn(want.sizes());
    const auto wantGrad = torch::autograd::grad({(want * weights).sum()}, {a, b});
    const torch::Tensor got = BatchedMatmul(a, b);
    ASSERT_EQ(got.sizes(), want.sizes());
    EXPECT_TRUE(got.is_contiguous());
    EXPECT_LT(RelativeError(got, want), 1e-5);
    const auto gotGrad = torch::autograd::grad({(got * weights).sum()}, {a, b});
    ASSERT_EQ(gotGrad[0].sizes(), a.sizes());
    ASSERT_EQ(gotGrad[1].sizes(), b.sizes());
    EXPECT_LT(RelativeError(gotGrad[0], wantGrad[0]), 1e-5);
    EXPECT_LT(RelativeError(gotGrad[1], wantGrad[1]), 1e-5);
  }
}

TEST(BatchedMatmul, LargeBatchIsDeterministic) {
  // Many matrices over several threads: every run gives the same bits.
  torch::manual_seed(6);
  const int threads = torch::get_num_threads();
  torch::set_num_threads(2);
  const torch::Tensor a = torch::randn({64, 33, 16}), b = torch::randn({64, 16, 29});
  const torch::Tensor first = BatchedMatmul(a, b);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(torch::equal(first, BatchedMatmul(a, b)));
  EXPECT_LT(RelativeError(first, torch::matmul(a, b)), 1e-5);
  torch::set_num_threads(threads);
}

TEST(BatchedMatmul, OtherShapesFallBackToTorchMatmul) {
  torch::manual_seed(7);
  const torch::Tensor a = torch::randn({2, 3, 4, 5}), w = torch::randn({3, 5, 2});  // broadcast over the first dim
  EXPECT_TRUE(torch::allclose(BatchedMatmul(a, w), torch::matmul(a, w)));
  const torch::Tensor ad = torch::randn({2, 3, 4}, torch::kFloat64), bd = torch::randn({2, 4, 5}, torch::kFloat64);
  EXPECT_TRUE(torch::allclose(BatchedMatmul(ad, bd), torch::matmul(ad, bd)));
  EXPECT_THROW(BatchedMatmul(torch::randn({2, 3, 4}), torch::randn({2, 5, 4})), c10::Error);
}

TEST(BlasGemm, EqualsTorchForEveryTransposeAndLeadingDimension) {
  infer::SingleThreadedBlas();
  ASSERT_TRUE(infer::BlasActive()) << "LibTorch's OpenBLAS (libopenblas0-pthread), on one thread";
  torch::manual_seed(10);
  const int m = 7, n = 5, k = 9, pad = 3;  // operands inside wider rows: leading dimensions > columns
  for (const bool ta : {false, true}) {
    for (const bool tb : {false, true}) {
      SCOPED_TRACE(std::string(ta ? "A^T" : "A") + (tb ? " B^T" : " B"));
      const torch::Tensor a = torch::randn({ta ? k : m, (ta ? m : k) + pad}), b = torch::randn({tb ? n : k, (tb ? k : n) + pad});
      torch::Tensor c = torch::full({m, n + pad}, 7.0f);
      ASSERT_TRUE(infer::BlasGemm(ta, tb, m, n, k, a.data_ptr<float>(), static_cast<int>(a.size(1)), b.data_ptr<float>(),
                                  static_cast<int>(b.size(1)), c.data_ptr<float>(), static_cast<int>(c.size(1))));
      const torch::Tensor opA = ta ? a.narrow(1, 0, m).t() : a.narrow(1, 0, k);
      const torch::Tensor opB = tb ? b.narrow(1, 0, k).t() : b.narrow(1, 0, n);
      EXPECT_LT(RelativeError(c.narrow(1, 0, n), torch::matmul(opA, opB)), 1e-6);
      EXPECT_TRUE(torch::equal(c.narrow(1, n, pad), torch::full({m, pad}, 7.0f))) << "columns beyond n untouched";
    }
  }
  infer::AllowBlas(false);
  EXPECT_FALSE(infer::BlasActive());
  float one = 1, out = 5;
  EXPECT_FALSE(infer::BlasGemm(false, false, 1, 1, 1, &one, 1, &one, 1, &out, 1));
  EXPECT_EQ(out, 5.0f) << "not computed when forbidden";
  infer::AllowBlas(true);
}

/// Runs `body` with the fused attentions' head products by Eigen, then by OpenBLAS on one
/// thread (the trainer's configuration; infer/blas.h).
template <class Body>
void ForBothHeadProductPaths(const Body& body) {
  infer::SingleThreadedBlas();
  for (const bool blas : {false, true}) {
    SCOPED_TRACE(blas ? "OpenBLAS head products" : "Eigen head products");
    infer::AllowBlas(blas);
    EXPECT_EQ(infer::BlasActive(), blas) << "LibTorch's OpenBLAS (libopenblas0-pthread), on one thread";
    body();
  }
  infer::AllowBlas(true);
}

TEST(MultiHeadAttention, FusedEqualsSoftmaxOfProductsInValueAndGradient) {
  ForBothHeadProductPaths([] {
    torch::manual_seed(9);
    const int64_t b = 3, n = 13, heads = 4, dk = 5, d = heads * dk;
    // As the AM encoder passes them: Q, K and V side by side in one projection.
    const torch::Tensor qkv = torch::randn({b, n, 3 * d}).mul_(2).requires_grad_(true);
    auto split = [&](const torch::Tensor& x) { return x.view({b, n, heads, dk}).transpose(1, 2); };
    const std::vector<torch::Tensor> c = qkv.chunk(3, -1);
    const torch::Tensor want = torch::matmul(torch::softmax(torch::matmul(split(c[0]), split(c[1]).transpose(-2, -1)), -1),
                                             split(c[2])).transpose(1, 2).reshape({b, n, d});
    const torch::Tensor got = train::MultiHeadAttention(qkv, heads);
    ASSERT_EQ(got.sizes(), want.sizes());
    EXPECT_LT(RelativeError(got, want), 1e-5);
    const torch::Tensor weights = torch::randn(want.sizes());
    const torch::Tensor wantGrad = torch::autograd::grad({(want * weights).sum()}, {qkv})[0];
    const torch::Tensor gotGrad = torch::autograd::grad({(got * weights).sum()}, {qkv})[0];
    EXPECT_LT(RelativeError(gotGrad, wantGrad), 1e-5);
    // Other dtypes take the unfused path.
    const torch::Tensor qkvD = qkv.detach().to(torch::kFloat64);
    EXPECT_LT(RelativeError(train::MultiHeadAttention(qkvD, heads).to(torch::kFloat32), want), 1e-5);
    EXPECT_THROW(train::MultiHeadAttention(torch::randn({b, n, 3 * d + 1}), heads), c10::Error);
  });
}

TEST(Glimpse, FusedEqualsMaskedSoftmaxOfProductsInValueAndGradient) {
  ForBothHeadProductPaths([] {
    torch::manual_seed(11);
    const int64_t b = 3, t = 7, n = 10, heads = 4, dk = 3, d = heads * dk;
    // As the decoder passes them: keys and values as chunks of one [B, N, 3D] projection.
    const torch::Tensor q = torch::randn({b, t, d}).mul_(2).requires_grad_(true);
    const torch::Tensor kvl = torch::randn({b, n, 3 * d}).requires_grad_(true);
    const std::vector<torch::Tensor> c = kvl.chunk(3, -1);
    torch::Tensor feasible = torch::rand({b, t, n}) < 0.4;
    feasible.index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 0}, true);  // the depot, always
    const torch::Tensor mask =
        torch::zeros({b, t, n}).masked_fill_(feasible.logical_not(), -std::numeric_limits<float>::infinity());
    const torch::Tensor qh = q.view({b, t, heads, dk}).transpose(1, 2);
    const torch::Tensor kh = c[0].reshape({b, n, heads, dk}).permute({0, 2, 3, 1});
    const torch::Tensor vh = c[1].reshape({b, n, heads, dk}).transpose(1, 2);
    const torch::Tensor att = torch::softmax(torch::matmul(qh, kh) + mask.unsqueeze(1), -1);
    const torch::Tensor want = torch::matmul(att, vh).transpose(1, 2).reshape({b, t, d});
    const torch::Tensor got = train::Glimpse(q, c[0], c[1], mask, heads);
    ASSERT_EQ(got.sizes(), want.sizes());
    EXPECT_LT(RelativeError(got, want), 1e-5);
    const torch::Tensor weights = torch::randn(want.sizes());
    const auto wantGrad = torch::autograd::grad({(want * weights).sum()}, {q, kvl});
    const auto gotGrad = torch::autograd::grad({(got * weights).sum()}, {q, kvl});
    for (int i = 0; i < 2; ++i) EXPECT_LT(RelativeError(gotGrad[i], wantGrad[i]), 1e-5) << "input " << i;
    // An infeasible node is not attended to at all: its value does not change the glimpse.
    torch::Tensor only = torch::zeros({b, t, n}).fill_(-std::numeric_limits<float>::infinity());
    only.index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 0}, 0.0f);
    const torch::Tensor values = c[1].detach().clone();
    const torch::Tensor depotOnly = train::Glimpse(q.detach(), c[0].detach(), values, only, heads);
    EXPECT_TRUE(torch::equal(depotOnly, values.index({torch::indexing::Slice(), torch::indexing::Slice(0, 1)}).expand({b, t, d})));
    EXPECT_THROW(train::Glimpse(q, c[0], c[1], mask.index({torch::indexing::Slice(), torch::indexing::Slice(0, 2)}), heads),
                 c10::Error);
  });
}

// Dynamic decoders: per head, the features' terms sum_f c[b,h,t,f] x[b,f,t,j] added to
// the scores, fused; values and gradients (of q, keys, values and the coefficients)
// against the unfused products, and a float64 input takes the unfused path.
TEST(Glimpse, DynamicTermsEqualTheUnfusedScoresInValueAndGradient) {
  ForBothHeadProductPaths([] {
    torch::manual_seed(12);
    const int64_t b = 3, t = 6, n = 9, heads = 2, dk = 4, d = heads * dk, f = 5;
    const torch::Tensor q = torch::randn({b, t, d}).requires_grad_(true);
    const torch::Tensor kvl = torch::randn({b, n, 3 * d}).requires_grad_(true);
    const std::vector<torch::Tensor> c = kvl.chunk(3, -1);
    const torch::Tensor coefficients = torch::randn({b, heads, t, f}).requires_grad_(true);
    const torch::Tensor features = torch::rand({b, f, t, n});
    torch::Tensor feasible = torch::rand({b, t, n}) < 0.5;
    feasible.index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 0}, true);
    const torch::Tensor mask =
        torch::zeros({b, t, n}).masked_fill_(feasible.logical_not(), -std::numeric_limits<float>::infinity());
    const torch::Tensor qh = q.view({b, t, heads, dk}).transpose(1, 2);
    const torch::Tensor kh = c[0].reshape({b, n, heads, dk}).permute({0, 2, 3, 1});
    const torch::Tensor vh = c[1].reshape({b, n, heads, dk}).transpose(1, 2);
    torch::Tensor scores = torch::matmul(qh, kh) + mask.unsqueeze(1);
    for (int64_t i = 0; i < f; ++i) {
      scores = scores + coefficients.index({"...", torch::indexing::Slice(i, i + 1)}) * features.select(1, i).unsqueeze(1);
    }
    const torch::Tensor want = torch::matmul(torch::softmax(scores, -1), vh).transpose(1, 2).reshape({b, t, d});
    const torch::Tensor got = train::Glimpse(q, c[0], c[1], mask, heads, coefficients, features);
    ASSERT_EQ(got.sizes(), want.sizes());
    EXPECT_LT(RelativeError(got, want), 1e-5);
    const torch::Tensor weights = torch::randn(want.sizes());
    const auto wantGrad = torch::autograd::grad({(want * weights).sum()}, {q, kvl, coefficients});
    const auto gotGrad = torch::autograd::grad({(got * weights).sum()}, {q, kvl, coefficients});
    for (int i = 0; i < 3; ++i) EXPECT_LT(RelativeError(gotGrad[i], wantGrad[i]), 1e-5) << "input " << i;
    const torch::Tensor unfused = train::Glimpse(q.detach().to(torch::kFloat64), c[0].detach().to(torch::kFloat64),
                                                 c[1].detach().to(torch::kFloat64), mask.to(torch::kFloat64), heads,
                                                 coefficients.detach().to(torch::kFloat64), features.to(torch::kFloat64));
    EXPECT_LT(RelativeError(unfused.to(torch::kFloat32), want), 1e-5);
    EXPECT_THROW(train::Glimpse(q, c[0], c[1], mask, heads, coefficients, features.narrow(3, 0, n - 1)), c10::Error);
  });
}

TEST(Linear, RowBlocksEqualTorchLinearAndReluInValueAndGradient) {
  torch::manual_seed(10);
  const int threads = torch::get_num_threads();
  torch::set_num_threads(2);
  // Above and below the parallel threshold, with and without a bias, 2-d and 3-d inputs.
  for (const std::vector<int64_t>& shape : {std::vector<int64_t>{7, 201, 24}, {train::kParallelLinearRows + 3, 24}, {5, 24}}) {
    for (auto [withBias, relu] : {std::pair{true, false}, {false, false}, {true, true}, {false, true}}) {
      SCOPED_TRACE(std::to_string(shape.size()) + "-d, " + std::to_string(shape[0]) + " rows, bias " +
                   std::to_string(withBias) + ", relu " + std::to_string(relu));
      const torch::Tensor x = torch::randn(shape).requires_grad_(true);
      const torch::Tensor w = torch::randn({40, 24}).requires_grad_(true);
      const torch::Tensor bias = withBias ? torch::randn({40}).requires_grad_(true) : torch::Tensor();
      auto linear = [&] { return relu ? train::LinearRelu(x, w, bias) : train::Linear(x, w, bias); };
      const torch::Tensor torchLinear = torch::nn::functional::linear(x, w, bias);
      const torch::Tensor want = relu ? torch::relu(torchLinear) : torchLinear;
      const torch::Tensor got = linear();
      ASSERT_EQ(got.sizes(), want.sizes());
      EXPECT_LT(RelativeError(got, want), 1e-5);
      const torch::Tensor weights = torch::randn(want.sizes());
      std::vector<torch::Tensor> inputs = {x, w};
      if (withBias) inputs.push_back(bias);
      const auto wantGrad = torch::autograd::grad({(want * weights).sum()}, inputs);
      const auto gotGrad = torch::autograd::grad({(got * weights).sum()}, inputs);
      for (size_t i = 0; i < inputs.size(); ++i) {
        ASSERT_EQ(gotGrad[i].sizes(), inputs[i].sizes()) << "input " << i;
        EXPECT_LT(RelativeError(gotGrad[i], wantGrad[i]), 1e-5) << "input " << i;
      }
      // The same bits on every run (fixed row blocks for a thread count).
      const auto again = torch::autograd::grad({(linear() * weights).sum()}, inputs);
      for (size_t i = 0; i < inputs.size(); ++i) EXPECT_TRUE(torch::equal(gotGrad[i], again[i])) << "input " << i;
    }
  }
  torch::set_num_threads(threads);
}

TEST(KoolInit, UniformWeightsButBatchNormAtPyTorchDefaults) {
  infer::ModelConfig config;
  config.kind = infer::ModelKind::kAm;
  torch::manual_seed(8);
  train::PolicyNet net(config);
  train::KoolInit(*net);
  int batchNorms = 0;
  for (const auto& p : net->named_parameters()) {
    const std::string& name = p.key();
    const torch::Tensor& t = p.value();
    if (name.find(".bn") != std::string::npos) {
      ++batchNorms;
      const double want = name.find(".weight") != std::string::npos ? 1.0 : 0.0;
      EXPECT_TRUE(torch::equal(t, torch::full_like(t, want))) << name;
    } else {
      const double bound = 1.0 / std::sqrt(static_cast<double>(t.size(-1)));
      EXPECT_LE(t.abs().max().item<double>(), bound) << name;
      EXPECT_GT(t.abs().max().item<double>(), 0.5 * bound) << name;
    }
  }
  EXPECT_EQ(batchNorms, 4 * config.layers);  // gain and shift of two per layer
}

}  // namespace
}  // namespace mrta
