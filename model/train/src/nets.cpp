#include "nets.h"

#include "rollout.h"

#include "bmm.h"
#include "communicator.h"

#include "mrta/infer/features.h"

#include "mrta/train/init.h"

#include <cmath>

namespace mrta::train {

using torch::indexing::None;
using torch::indexing::Slice;

namespace {

torch::nn::Linear MakeLinear(torch::nn::Module& parent, const std::string& name, int64_t in, int64_t out, bool bias) {
  return parent.register_module(name, torch::nn::Linear(torch::nn::LinearOptions(in, out).bias(bias)));
}

/// layer(x) through train::Linear (row blocks over the threads).
torch::Tensor Apply(const torch::nn::Linear& layer, const torch::Tensor& x) { return Linear(x, layer->weight, layer->bias); }

Communicator* g_batchNormComm = nullptr;  // SetBatchNormCommunicator

/// Batch normalisation of x [M, D] in training mode over every rank's rows: the sums of
/// x and x^2 all-reduced forward, those of dy and dy * x-hat backward (the gradients of
/// weight and bias stay this rank's share, summed with the others' by the trainer).
struct SyncBatchNorm : torch::autograd::Function<SyncBatchNorm> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias, torch::nn::BatchNorm1dImpl* bn) {
    const int64_t d = x.size(1);
    const torch::Tensor x64 = x.to(torch::kFloat64);
    torch::Tensor sums = torch::cat({x64.sum(0), (x64 * x64).sum(0), torch::full({1}, double(x.size(0)), torch::kFloat64)}).contiguous();
    g_batchNormComm->AllReduceSum(sums.data_ptr<double>(), static_cast<size_t>(sums.numel()));
    const double n = sums[2 * d].item<double>();
    const torch::Tensor mean = sums.slice(0, 0, d) / n;
    const torch::Tensor var = (sums.slice(0, d, 2 * d) / n - mean * mean).clamp_min(0);
    const double eps = bn->options.eps();
    const torch::Tensor invstd = (var + eps).rsqrt().to(torch::kFloat32);
    const torch::Tensor xhat = (x - mean.to(torch::kFloat32)) * invstd;
    {
      torch::NoGradGuard noGrad;
      const double momentum = bn->options.momentum().value_or(0.1);
      bn->running_mean.mul_(1 - momentum).add_(mean.to(torch::kFloat32), momentum);
      bn->running_var.mul_(1 - momentum).add_((var * (n / std::max(1.0, n - 1))).to(torch::kFloat32), momentum);
      bn->num_batches_tracked.add_(1);
    }
    ctx->save_for_backward({xhat, invstd, weight});
    ctx->saved_data["n"] = n;
    return xhat * weight + bias;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &xhat = saved[0], &invstd = saved[1], &weight = saved[2];
    const double n = ctx->saved_data["n"].toDouble();
    const torch::Tensor dy = grads[0];
    const int64_t d = xhat.size(1);
    const torch::Tensor dBias = dy.sum(0), dWeight = (dy * xhat).sum(0);
    torch::Tensor sums = torch::cat({dBias, dWeight}).to(torch::kFloat64).contiguous();
    g_batchNormComm->AllReduceSum(sums.data_ptr<double>(), static_cast<size_t>(sums.numel()));
    const torch::Tensor meanDy = (sums.slice(0, 0, d) / n).to(torch::kFloat32);
    const torch::Tensor meanDyXhat = (sums.slice(0, d, 2 * d) / n).to(torch::kFloat32);
    const torch::Tensor dx = weight * invstd * (dy - meanDy - xhat * meanDyXhat);
    return {dx, dWeight, dBias, torch::Tensor()};
  }
};

/// bn(x), over every rank's batch when data-parallel and training.
torch::Tensor Normalize(torch::nn::BatchNorm1d& bn, const torch::Tensor& x) {
  if (!g_batchNormComm || !bn->is_training()) return bn(x);
  return SyncBatchNorm::apply(x, bn->weight, bn->bias, bn.get());
}

}  // namespace

void SetBatchNormCommunicator(Communicator* comm) { g_batchNormComm = comm && comm->WorldSize() > 1 ? comm : nullptr; }

AttentionLayerImpl::AttentionLayerImpl(int embed, int heads_, int feedForward) : heads(heads_) {
  wq = MakeLinear(*this, "wq", embed, embed, false);
  wk = MakeLinear(*this, "wk", embed, embed, false);
  wv = MakeLinear(*this, "wv", embed, embed, false);
  wo = MakeLinear(*this, "wo", embed, embed, false);
  bn1 = register_module("bn1", torch::nn::BatchNorm1d(embed));
  ff1 = MakeLinear(*this, "ff1", embed, feedForward, true);
  ff2 = MakeLinear(*this, "ff2", feedForward, embed, true);
  bn2 = register_module("bn2", torch::nn::BatchNorm1d(embed));
}

torch::Tensor AttentionLayerImpl::forward(const torch::Tensor& h) {
  const int64_t b = h.size(0), n = h.size(1), d = h.size(2), dk = d / heads;
  // The 1/sqrt(dk) scale folded into W_q (a D x D matrix) rather than applied to the
  // [B, H, n, n] scores: one pass less over the largest tensor, forward and backward.
  // Q, K and V in one product of the stacked weights (one pass over h), read by the
  // fused attention in place.
  const torch::Tensor wqkv = torch::cat({wq->weight * (1.0 / std::sqrt(static_cast<double>(dk))), wk->weight, wv->weight});
  const torch::Tensor mha = Apply(wo, MultiHeadAttention(Linear(h, wqkv), heads));
  const torch::Tensor x = Normalize(bn1, (h + mha).view({-1, d})).view({b, n, d});
  const torch::Tensor ff = Apply(ff2, LinearRelu(x, ff1->weight, ff1->bias));
  return Normalize(bn2, (x + ff).view({-1, d})).view({b, n, d});
}

PolicyNetImpl::PolicyNetImpl(const infer::ModelConfig& config) : m_config(config) {
  const std::string problem = config.Check();
  if (!problem.empty()) throw std::invalid_argument("model config: " + problem);
  const int d = config.embed;
  enc = register_module("enc", std::make_shared<torch::nn::Module>());
  dec = register_module("dec", std::make_shared<torch::nn::Module>());
  depot = MakeLinear(*enc, "depot", 2, d, true);
  if (config.kind == infer::ModelKind::kCam) {
    camD = MakeLinear(*enc, "d", 3, d, true);
    camNb = MakeLinear(*enc, "nb", 3, d, true);
    camF = MakeLinear(*enc, "f", d, d, true);
  } else {
    amInit = MakeLinear(*enc, "init", 3, d, true);
    layers = enc->register_module("layers", torch::nn::ModuleList());
    for (int l = 0; l < config.layers; ++l) layers->push_back(AttentionLayer(d, config.heads, config.feedForward));
  }
  fixed = MakeLinear(*dec, "fixed", d, d, false);
  node = MakeLinear(*dec, "node", d, 3 * d, false);
  out = MakeLinear(*dec, "out", d, d, false);
  ctx = MakeLinear(*dec, "ctx", config.ContextSize(), d, false);
  if (config.context == infer::ContextKind::kPooled) other = MakeLinear(*dec, "other", infer::kOtherFeatures, d, true);
  if (config.fleet == infer::FleetCode::kHat) fleet = MakeLinear(*dec, "fleet", infer::kFleetCodes, d, false);
  if (infer::FeaturesOf(config.dynamic).Any()) {
    const int f = infer::FeaturesOf(config.dynamic).Columns();
    dynGlimpse = MakeLinear(*dec, "dyn_glimpse", f, d, false);
    dynLogit = MakeLinear(*dec, "dyn_logit", f, d, false);
  }
}

torch::Tensor PolicyNetImpl::Encode(const torch::Tensor& nodes, const torch::Tensor& neighbours) {
  const int64_t b = nodes.size(0), n = nodes.size(1) - 1;
  const torch::Tensor h0 = depot(nodes.index({Slice(), Slice(0, 1), Slice(0, 2)}));
  const torch::Tensor tasks = nodes.index({Slice(), Slice(1, None)});
  if (m_config.kind == infer::ModelKind::kAm) {
    torch::Tensor h = torch::cat({h0, amInit(tasks)}, 1);
    for (const auto& layer : *layers) h = layer->as<AttentionLayer>()->forward(h);
    return h;
  }
  // CAM, Eqs. 3-6: F_i = sum over {F^d_i, F^Nb_ij} of (W_f v + b_f), factored as
  // W_f (F^d_i + W_Nb S_i + k b_Nb) + (k + 1) b_f with S_i = sum_j (d_j - d_i).
  const int64_t k = infer::EffectiveNeighbours(m_config.neighbours, static_cast<int>(n));
  if (k > 0 && (!neighbours.defined() || neighbours.size(0) != b || neighbours.size(1) != n || neighbours.size(2) != k)) {
    throw std::invalid_argument("PolicyNet::Encode: CAM needs neighbours [B, N, " + std::to_string(k) + "]");
  }
  torch::Tensor s = torch::zeros_like(tasks);
  if (k > 0) {
    const torch::Tensor idx = neighbours.reshape({b, n * k, 1}).expand({b, n * k, 3});
    const torch::Tensor nb = nodes.gather(1, idx).view({b, n, k, 3});
    s = (nb - tasks.unsqueeze(2)).sum(2);
  }
  const torch::Tensor inner = camD(tasks) + torch::matmul(s, camNb->weight.t()) + static_cast<double>(k) * camNb->bias;
  const torch::Tensor f = torch::matmul(inner, camF->weight.t()) + static_cast<double>(k + 1) * camF->bias;
  return torch::cat({h0, f}, 1);
}

torch::Tensor CoverTensor(const std::vector<uint8_t>& codes, std::vector<int64_t> shape) {
  const torch::Tensor c = torch::from_blob(const_cast<uint8_t*>(codes.data()), shape, torch::kUInt8).to(torch::kFloat32);
  // IEEE division, correctly rounded as infer::CoverFraction's 1.0f / (1 + c).
  return torch::where(c > 0, torch::div(torch::ones_like(c), c.clamp_min(1.0f)), torch::zeros_like(c));
}

torch::Tensor OthersMask(const RolloutBatch& r) {
  const torch::Tensor count =
      torch::from_blob(const_cast<int*>(r.otherCount.data()), {r.missions, r.steps, 1}, torch::kInt32).to(torch::kInt64);
  return torch::arange(r.others, torch::kInt64).view({1, 1, r.others}) < count;
}

DecisionBatch RecordedDecisions(const infer::ModelConfig& model, const RolloutBatch& r, int fleet) {
  const int b = r.missions, t = r.steps, nodes = r.nodes;
  auto floats = [](const std::vector<float>& v, std::vector<int64_t> shape) {
    return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32);
  };
  auto bytes = [](const std::vector<uint8_t>& v, std::vector<int64_t> shape, torch::ScalarType to) {
    return torch::from_blob(const_cast<uint8_t*>(v.data()), shape, torch::kUInt8).to(to);
  };
  DecisionBatch d;
  d.current = torch::from_blob(const_cast<int64_t*>(r.current.data()), {b, t}, torch::kInt64);
  d.own = floats(r.own, {b, t, infer::kOwnFeatures});
  d.robots = floats(r.robots, {b, t, r.robotsWidth});
  if (model.context == infer::ContextKind::kPooled) {
    d.others = floats(r.otherFeatures, {b, t, r.others, infer::kOtherFeatures});
    d.othersMask = OthersMask(r);
  }
  d.feasible = bytes(r.feasible, {b, t, nodes}, torch::kBool);
  const infer::DynamicFeatureSet features = infer::FeaturesOf(model.dynamic);
  if (features.rival) d.rivals = bytes(r.rivals, {b, t, nodes}, torch::kFloat32);
  if (features.lastChance) d.last = bytes(r.last, {b, t, nodes}, torch::kFloat32);
  if (features.cover) d.cover = CoverTensor(r.cover, {b, t, nodes});
  if (model.fleet == infer::FleetCode::kHat) d.fleet = FleetTensor(fleet, b, t);
  return d;
}

torch::Tensor FleetTensor(int robots, int64_t b, int64_t t) {
  std::vector<float> hats(infer::kFleetCodes);
  infer::FleetHats(robots, hats.data());
  return torch::tensor(hats).view({1, 1, infer::kFleetCodes}).expand({b, t, infer::kFleetCodes}).contiguous();
}

torch::Tensor CamEncodeLiteral(PolicyNetImpl& net, const torch::Tensor& nodes, const torch::Tensor& neighbours) {
  const int64_t b = nodes.size(0), n = nodes.size(1) - 1, k = neighbours.size(2);
  const torch::Tensor tasks = nodes.index({Slice(), Slice(1, None)});
  const torch::Tensor idx = neighbours.reshape({b, n * k, 1}).expand({b, n * k, 3});
  const torch::Tensor nb = nodes.gather(1, idx).view({b, n, k, 3});
  const torch::Tensor fd = net.camD(tasks);                           // [B, N, D]
  const torch::Tensor fnb = net.camNb(nb - tasks.unsqueeze(2));       // [B, N, k, D]
  const torch::Tensor f = net.camF(fd) + net.camF(fnb).sum(2);        // W_f to each vector, summed
  return torch::cat({net.depot(nodes.index({Slice(), Slice(0, 1), Slice(0, 2)})), f}, 1);
}

Precomputed PolicyNetImpl::Precompute(const torch::Tensor& h, const torch::Tensor& nodes, const torch::Tensor& known) {
  if (infer::FeaturesOf(m_config.dynamic).Any() && !nodes.defined()) {
    throw std::invalid_argument("PolicyNet::Precompute: a dynamic decoder needs the node features");
  }
  Precomputed p;
  p.nodes = nodes;
  if (known.defined()) {
    const torch::Tensor rows = known.unsqueeze(-1).to(h.dtype());  // [B, N+1, 1]
    p.h = h * rows;
    p.fixedQuery = fixed(p.h.sum(1) / rows.sum(1).clamp_min(1.0));
  } else {
    p.h = h;
    p.fixedQuery = fixed(h.mean(1));
  }
  const std::vector<torch::Tensor> kvl = Apply(node, p.h).chunk(3, -1);
  p.keys = kvl[0];
  p.values = kvl[1];
  p.logitKeys = kvl[2];
  return p;
}

torch::Tensor PolicyNetImpl::LogProbs(const Precomputed& pre, const DecisionBatch& d) {
  const int64_t b = pre.h.size(0), dim = pre.h.size(2);
  const int64_t t = d.current.size(1), heads = m_config.heads, dk = dim / heads;
  const torch::Tensor hc = pre.h.gather(1, d.current.unsqueeze(-1).expand({b, t, dim}));  // [B, T, D]
  torch::Tensor ctxIn;
  if (m_config.context == infer::ContextKind::kPaper) {
    ctxIn = torch::cat({d.own, hc, d.robots}, -1);
  } else {
    torch::Tensor pooled = torch::zeros({b, t, dim}, pre.h.options());
    if (d.others.defined() && d.others.size(2) > 0) {
      const torch::Tensor present = d.othersMask.defined() ? d.othersMask
                                                           : torch::ones(d.others.sizes().slice(0, 3), torch::kBool);
      const torch::Tensor mask = present.unsqueeze(-1).to(pre.h.dtype());  // [B, T, R-1, 1]
      const torch::Tensor phi = torch::relu(other(d.others)) * mask;
      pooled = phi.sum(2) / mask.sum(2).clamp_min(1.0);
    }
    ctxIn = torch::cat({d.own, hc, pooled, d.robots}, -1);
  }
  torch::Tensor q = pre.fixedQuery.unsqueeze(1) + Apply(ctx, ctxIn);  // [B, T, D]
  if (m_config.fleet == infer::FleetCode::kHat) {
    if (!d.fleet.defined()) throw std::invalid_argument("PolicyNet::LogProbs: a hat fleet code needs DecisionBatch::fleet");
    q = q + fleet(d.fleet);
  }

  // Glimpse: per head softmax(q_h . K_h / sqrt(dk)) V_h over feasible nodes, then W_out.
  // The [B, H, T, N+1] scores dominate the step (memory-bound), so the 1/sqrt(dk) scale
  // goes on q, and the mask is added (0 or -inf) rather than masked_fill'ed.
  const float negInf = -std::numeric_limits<float>::infinity();
  const torch::Tensor maskAdd =
      torch::zeros(d.feasible.sizes(), pre.h.options()).masked_fill_(d.feasible.logical_not(), negInf);  // [B, T, N+1]
  const torch::Tensor qs = q / std::sqrt(static_cast<double>(dk));  // [B, T, D]
  const infer::DynamicFeatureSet features = infer::FeaturesOf(m_config.dynamic);
  const bool dynamic = features.Any();
  // Dynamic features [B, T, N+1] each, as infer::DynamicFeatures, RivalFeatures,
  // LastChanceFeatures and CoverFeatures (inputs: no gradient).
  std::vector<torch::Tensor> dyn;
  torch::Tensor glimpses;  // [B, T, D]: the heads' glimpses side by side
  if (!dynamic) {
    // Fused per (mission, head): the scores and probabilities stay in the cache.
    glimpses = Glimpse(qs, pre.keys, pre.values, maskAdd, heads);
  } else {
    // The dynamic features of every decision, from the node features and the time.
    const torch::Tensor cur = pre.nodes.gather(1, d.current.unsqueeze(-1).expand({b, t, 3}));  // [B, T, 3]
    const torch::Tensor delta = pre.nodes.index({Slice(), None, Slice(), Slice(0, 2)}) -
                                cur.index({Slice(), Slice(), None, Slice(0, 2)});            // [B, T, N+1, 2]
    const torch::Tensor distance = delta.pow(2).sum(-1).sqrt();
    torch::Tensor slack = pre.nodes.index({Slice(), None, Slice(), 2}) - d.own.index({Slice(), Slice(), Slice(0, 1)}) -
                          distance * infer::kTravelPerLength;
    slack.index_put_({Slice(), Slice(), 0}, 0.0);
    dyn = {distance, slack};
    // The named features in their columns (infer/config.h).
    if (features.rival) {
      if (!d.rivals.defined()) throw std::invalid_argument("PolicyNet::LogProbs: this decoder needs DecisionBatch::rivals");
      dyn.push_back(d.rivals);
    }
    if (features.lastChance) {
      if (!d.last.defined()) throw std::invalid_argument("PolicyNet::LogProbs: this decoder needs DecisionBatch::last");
      dyn.push_back(d.last);
    }
    if (features.cover) {
      if (!d.cover.defined()) throw std::invalid_argument("PolicyNet::LogProbs: a cover decoder needs DecisionBatch::cover");
      dyn.push_back(d.cover);
    }
    // Keys K_j + A [features_j]: q_h . A_h [features] more (q_h already scaled), the
    // features' terms added to the scores inside the fused glimpse.
    const torch::Tensor qh = qs.view({b, t, heads, dk}).permute({0, 2, 1, 3});                        // [B, H, T, dk]
    const torch::Tensor ah = dynGlimpse->weight.view({heads, dk, static_cast<int64_t>(dyn.size())});  // [H, dk, F]
    const torch::Tensor cq = torch::matmul(qh, ah);                                                  // [B, H, T, F]
    glimpses = Glimpse(qs, pre.keys, pre.values, maskAdd, heads, cq, torch::stack(dyn, 1));
  }
  const torch::Tensor glimpse = Apply(out, glimpses);

  // Logits: C tanh(g . K_logit / sqrt(D)), infeasible -inf, log-softmax.
  torch::Tensor logits = BatchedMatmul(glimpse, pre.logitKeys.transpose(1, 2));
  if (dynamic) {
    const torch::Tensor cg = torch::matmul(glimpse, dynLogit->weight);  // [B, T, F]
    for (size_t i = 0; i < dyn.size(); ++i) {
      const int64_t f = static_cast<int64_t>(i);
      logits = logits + cg.index({"...", Slice(f, f + 1)}) * dyn[i];
    }
  }
  logits = logits / std::sqrt(static_cast<double>(dim));
  logits = m_config.tanhClip * torch::tanh(logits);
  logits = logits + maskAdd;
  return torch::log_softmax(logits, -1);
}

infer::WeightFile PolicyNetImpl::ToWeights() {
  infer::WeightFile w;
  w.config = m_config;
  std::map<std::string, torch::Tensor> all;
  for (const auto& p : named_parameters()) all[p.key()] = p.value();
  for (const auto& p : named_buffers()) all[p.key()] = p.value();
  for (const infer::TensorSpec& spec : infer::ArchitectureTensors(m_config)) {
    auto it = all.find(spec.name);
    if (it == all.end()) throw std::logic_error("PolicyNet has no tensor " + spec.name);
    const torch::Tensor c = it->second.detach().to(torch::kFloat32).contiguous().cpu();
    infer::Tensor t;
    t.shape.assign(c.sizes().begin(), c.sizes().end());
    t.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    w.tensors[spec.name] = std::move(t);
  }
  return w;
}

void PolicyNetImpl::LoadWeights(const infer::WeightFile& w) {
  const std::string problem = w.Validate();
  if (!problem.empty()) throw infer::WeightError("weights: " + problem);
  if (w.config.ToText() != m_config.ToText()) {
    throw infer::WeightError("weights: their config differs from the network's");
  }
  torch::NoGradGuard noGrad;
  std::map<std::string, torch::Tensor> all;
  for (const auto& p : named_parameters()) all[p.key()] = p.value();
  for (const auto& p : named_buffers()) all[p.key()] = p.value();
  for (const auto& [name, t] : w.tensors) {
    torch::Tensor src = torch::from_blob(const_cast<float*>(t.data.data()), t.shape, torch::kFloat32);
    all.at(name).copy_(src);
  }
}

void KoolInit(torch::nn::Module& module) {
  torch::NoGradGuard noGrad;
  for (auto& p : module.parameters()) {
    const double stdv = 1.0 / std::sqrt(static_cast<double>(p.size(-1)));
    p.uniform_(-stdv, stdv);
  }
  // Except batch normalisation: Kool's Normalization keeps PyTorch's affine defaults
  // (its own uniform init is commented out). Gains of +-1/sqrt(128), half of them
  // negative, shrink every AM layer's output to about a twentieth and leave the node
  // embeddings nearly alike; a trained AM kept gains of that size.
  for (const auto& m : module.modules()) {
    if (auto* bn = m->as<torch::nn::BatchNorm1dImpl>()) {
      bn->weight.fill_(1.0);
      bn->bias.zero_();
    }
  }
}

infer::WeightFile InitialWeights(const infer::ModelConfig& config, uint64_t seed) {
  torch::manual_seed(seed);
  PolicyNet net(config);
  KoolInit(*net);
  return net->ToWeights();
}

}  // namespace mrta::train
