// LibTorch building blocks of the networks: the batched products and the fused attention
// against torch::matmul and softmax (values and gradients, for every layout the networks
// pass them), and Kool's initialisation.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "bmm.h"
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

TEST(Attention, FusedEqualsSoftmaxOfProductsInValueAndGradient) {
  torch::manual_seed(9);
  const int64_t b = 3, n = 13, heads = 4, dk = 5;
  // As the AM encoder passes them: heads split from [B, n, H dk] projections.
  const torch::Tensor q0 = torch::randn({b, n, heads * dk}).mul_(2).requires_grad_(true);
  const torch::Tensor k0 = torch::randn({b, n, heads * dk}).requires_grad_(true);
  const torch::Tensor v0 = torch::randn({b, n, heads * dk}).requires_grad_(true);
  auto split = [&](const torch::Tensor& x) { return x.view({b, n, heads, dk}).transpose(1, 2); };
  const torch::Tensor q = split(q0), k = split(k0), v = split(v0);
  const torch::Tensor want = torch::matmul(torch::softmax(torch::matmul(q, k.transpose(-2, -1)), -1), v);
  const torch::Tensor got = train::Attention(q, k, v);
  ASSERT_EQ(got.sizes(), want.sizes());
  EXPECT_LT(RelativeError(got, want), 1e-5);
  const torch::Tensor weights = torch::randn(want.sizes());
  const auto wantGrad = torch::autograd::grad({(want * weights).sum()}, {q0, k0, v0});
  const auto gotGrad = torch::autograd::grad({(got * weights).sum()}, {q0, k0, v0});
  for (int i = 0; i < 3; ++i) EXPECT_LT(RelativeError(gotGrad[i], wantGrad[i]), 1e-5) << "input " << i;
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
