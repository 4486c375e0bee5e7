// Eigen forward pass of CAM and AM (docs/model.md). Matrices are row-major so that a
// node's row (an embedding, a key, a value) is contiguous; a Linear layer stores
// weight [out, in] as torch does, so y = W x and Y = X W^T.
//
// Compiled once per instruction-set variant, into namespace MRTA_ISA_NAMESPACE
// (isa_generic, isa_avx2, ...) with that variant's -march (model/CMakeLists.txt); the
// public classes (network.cpp) call it through network_kernels.h. Everything here but
// Kernels() is in an anonymous namespace, and the build makes every other symbol of the
// variant's object local, Eigen's and the standard library's inline code included: two
// variants' copies of one template never meet at link time (docs/model.md, "Instruction
// sets").
#include "network_kernels.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <Eigen/Dense>

#include "mrta/infer/blas.h"
#include "mrta/infer/features.h"

#if !defined(MRTA_ISA_NAMESPACE)
#error "compile network_kernels.cpp through mrta_add_isa_kernels (model/CMakeLists.txt)"
#endif
// The decision's block kernels: on Eigen natively, with SIMD128 intrinsics on the web.
#if defined(__wasm_simd128__)
#include "network_simd128.h"
#else
#include "network_blocks_eigen.h"
#endif
#include "network_columns.h"
// The encoder's layers (after the kernels: the web's products are SIMD128 ones).
#include "network_layers.h"
#include "network_state.h"

namespace mrta::infer::MRTA_ISA_NAMESPACE {

namespace {

/// A Network's matrices and forward pass (network_kernels.h).
class NetworkImpl final : public NetworkCore {
 public:
  explicit NetworkImpl(const WeightFile& weights);
  void BeginEncode(const sim::Problem& p, EncodingCore* encoding) const override;
  bool EncodeStep(EncodingCore* encoding) const override;
  void EncodeFrom(const sim::Problem& p, const float* embeddings, EncodingCore* encoding) const override;
  void LogProbs(const sim::Mission& mission, EncodingCore* encoding, std::vector<float>* logProbs) const override;

 private:
  ModelConfig cfg;
  // Encoder.
  Linear depot, camD, camNb, camF, amInit;
  std::vector<AttentionLayer> layers;
  // Decoder.
  Linear fixed, node, out, other;
  Mat fleet;                  // D x kFleetCodes: `hat` fleet code
  Mat dynGlimpse, dynLogit;   // D x F: `slack` 2, `rivals` 3, `last` 4, `cover` 5
  Mat ctxOwn, ctxH, ctxRest;  // column blocks of W_ctx: [own 3 | h D | rest]
#if defined(__wasm_simd128__)
  Mat ctxT;  // [ctxOwn | ctxRest (| fleet)] transposed: a row per input of the query
  Mat outT;  // W_out transposed
#endif

  /// The encoder's input embedding of every node (the CAM's whole encoder). On the web
  /// the CAM's task rows are left to CamOutputRows: `camInner` gets what W_f multiplies.
  Mat InputEmbeddings(const sim::Problem& p, Mat* camInner) const;
  /// The web's CAM: task rows [r0, r1) of its embedding (rows 1 + r0 .. of `h`) from the
  /// rows of `inner` (InputEmbeddings' camInner), the numbers of a product of every row.
  void CamOutputRows(const Mat& inner, int r0, int r1, Mat* h) const;
  /// Rows [r0, r1) of head `hd` of the attention layer whose Q, K, V `run` holds, into
  /// its columns of `cat` (natively every row: kStepRows).
  void AttentionHead(const EncoderRun& run, int hd, int r0, int r1, Mat* cat) const;
  /// Starts a run: every node, or (`known` given) the depot and the tasks with known[k],
  /// encoded alone and put back in their rows, the encoding then of `knownVersion`.
  void StartRun(const sim::Problem& problem, const std::vector<uint8_t>* known, int knownVersion, EncodingState* e) const;
  /// Keys, values and the fixed query of embeddings `h` (row-major (N + 1) x D): the
  /// query from the mean of every row, or from `mean` (D values, the encoded rows') if given.
  /// On the web its products follow in PrecomputeStep calls (natively it does them all).
  void Precompute(const sim::Problem& problem, const float* h, const float* mean, EncodingCore* encoding) const;
  /// One step of the web's precomputation; true once it is done (natively at once).
  bool PrecomputeStep(EncodingState* encoding) const;
};

NetworkImpl::NetworkImpl(const WeightFile& w) {
  NetworkImpl& m = *this;
  m.cfg = w.config;
  m.depot = GetLinear(w, "enc.depot", true);
  if (m.cfg.kind == ModelKind::kCam) {
    m.camD = GetLinear(w, "enc.d", true);
    m.camNb = GetLinear(w, "enc.nb", true);
    m.camF = GetLinear(w, "enc.f", true);
  } else {
    m.amInit = GetLinear(w, "enc.init", true);
    for (int l = 0; l < m.cfg.layers; ++l) {
      const std::string p = "enc.layers." + std::to_string(l) + ".";
      m.layers.push_back({GetLinear(w, p + "wq", false), GetLinear(w, p + "wk", false),
                          GetLinear(w, p + "wv", false), GetLinear(w, p + "wo", false),
                          GetLinear(w, p + "ff1", true), GetLinear(w, p + "ff2", true),
                          GetNorm(w, p + "bn1"), GetNorm(w, p + "bn2")});
    }
  }
  m.fixed = GetLinear(w, "dec.fixed", false);
  m.node = GetLinear(w, "dec.node", false);
  m.out = GetLinear(w, "dec.out", false);
  const Mat ctx = GetLinear(w, "dec.ctx", false).w;
  const int d = m.cfg.embed;
  m.ctxOwn = ctx.leftCols(kOwnFeatures);
  m.ctxH = ctx.middleCols(kOwnFeatures, d);
  m.ctxRest = ctx.rightCols(ctx.cols() - kOwnFeatures - d);
  if (m.cfg.context == ContextKind::kPooled) m.other = GetLinear(w, "dec.other", true);
  if (m.cfg.fleet == FleetCode::kHat) m.fleet = GetLinear(w, "dec.fleet", false).w;
  if (m.cfg.dynamic != DynamicKind::kNone) {
    m.dynGlimpse = GetLinear(w, "dec.dyn_glimpse", false).w;
    m.dynLogit = GetLinear(w, "dec.dyn_logit", false).w;
  }
#if defined(__wasm_simd128__)
  // The decision's matrix-vector products read a column of the matrix per input.
  Mat query(d, m.ctxOwn.cols() + m.ctxRest.cols() + m.fleet.cols());
  query.leftCols(kOwnFeatures) = m.ctxOwn;
  query.middleCols(kOwnFeatures, m.ctxRest.cols()) = m.ctxRest;
  query.rightCols(m.fleet.cols()) = m.fleet;
  m.ctxT = query.transpose();
  m.outT = m.out.w.transpose();
#endif
}

Mat NetworkImpl::InputEmbeddings(const sim::Problem& p, Mat* camInner) const {
  const int n = p.NumTasks();
  const std::vector<float> f = NodeFeatures(p);
  const ConstMap feats(f.data(), n + 1, 3);
  Mat h(n + 1, cfg.embed);
  h.row(0) = depot.Rows(feats.topLeftCorner(1, 2));
  const Mat tasks = feats.bottomRows(n);
  if (cfg.kind == ModelKind::kCam) {
    // F_i = sum over {F^d_i, F^Nb_ij (j in Nb_i)} of (W_f v + b_f). W_f and W_Nb are
    // affine, so this equals W_f (F^d_i + W_Nb S_i + k b_Nb) + (k + 1) b_f with
    // S_i = sum_j (d_j - d_i): one product per node instead of k + 1.
    const int k = EffectiveNeighbours(cfg.neighbours, n);
    const std::vector<int> nb = Neighbours(p, cfg.neighbours);
    Mat s = Mat::Zero(n, 3);
    for (int i = 0; i < n; ++i) {
      for (int m = 0; m < k; ++m) s.row(i) += feats.row(nb[static_cast<size_t>(i) * k + m]) - tasks.row(i);
    }
#if defined(__wasm_simd128__)
    // W_f's product (N x D x D, the encoder's largest) follows in steps: CamOutputRows.
    Mat sNb;
    *camInner = camD.Rows(tasks);
    TimesTransposed(s, camNb.w, &sNb);
    *camInner += sNb;
    camInner->rowwise() += static_cast<float>(k) * camNb.b.transpose();
    return h;
#else
    (void)camInner;
    Mat inner = camD.Rows(tasks) + s * camNb.w.transpose();
    inner.rowwise() += static_cast<float>(k) * camNb.b.transpose();
    Mat fi = inner * camF.w.transpose();
    fi.rowwise() += static_cast<float>(k + 1) * camF.b.transpose();
    h.bottomRows(n) = fi;
    return h;
#endif
  }
  h.bottomRows(n) = amInit.Rows(tasks);
  return h;
}

void NetworkImpl::CamOutputRows(const Mat& inner, int r0, int r1, Mat* h) const {
#if defined(__wasm_simd128__)
  // As InputEmbeddings' product of every row: a row's sums do not depend on the block.
  const int k = EffectiveNeighbours(cfg.neighbours, static_cast<int>(inner.rows()));
  const int in = static_cast<int>(inner.cols()), out = static_cast<int>(camF.w.rows());
  TimesTransposedSimd(inner.data() + static_cast<size_t>(r0) * in, r1 - r0, in, camF.w.data(), out,
                      h->data() + static_cast<size_t>(1 + r0) * out);
  h->middleRows(1 + r0, r1 - r0).rowwise() += static_cast<float>(k + 1) * camF.b.transpose();
#else
  (void)inner, (void)r0, (void)r1, (void)h;
  throw std::logic_error("Network: CamOutputRows is the web's step");
#endif
}

void NetworkImpl::AttentionHead(const EncoderRun& r, int hd, int r0, int r1, Mat* cat) const {
  // Kool's multi-head attention: per head softmax(Q K^T / sqrt(dk)) V, concatenated (then W_o).
  const int dk = cfg.embed / cfg.heads;
  const float norm = 1.0f / std::sqrt(static_cast<float>(dk));
  const int n = static_cast<int>(r.q.rows()), d = cfg.embed;
#if defined(__wasm_simd128__)
  return AttentionHeadSimd(r.q.data(), r.k.data(), r.v.data(), n, d, dk, hd, r0, r1, norm, cat->data());
#endif
  (void)r0, (void)r1;  // natively a step is the whole head
  Mat a = (r.q.middleCols(hd * dk, dk) * r.k.middleCols(hd * dk, dk).transpose()) * norm;
  SoftmaxRows(&a);
  // A V_h (inner dimension n, dk columns): OpenBLAS when it may, reading and writing the
  // head's columns in place (blas.h); Eigen for Q_h K_h^T, of inner dimension dk.
  if (!BlasGemm(false, false, n, dk, n, a.data(), n, r.v.data() + hd * dk, d, cat->data() + hd * dk, d)) {
    cat->middleCols(hd * dk, dk) = a * r.v.middleCols(hd * dk, dk);
  }
}

void NetworkImpl::BeginEncode(const sim::Problem& p, EncodingCore* encoding) const {
  if (!p.Dynamic()) return StartRun(p, nullptr, -1, &static_cast<EncodingState&>(*encoding));
  // Dynamic missions: only the tasks known at the start (LogProbs re-encodes as more are).
  std::vector<uint8_t> known(static_cast<size_t>(p.NumNodes()), 1);
  for (int k = 1; k < p.NumNodes(); ++k) known[k] = p.ReleaseH(k) <= 0.0;
  StartRun(p, &known, 0, &static_cast<EncodingState&>(*encoding));
}

void NetworkImpl::StartRun(const sim::Problem& p, const std::vector<uint8_t>* known, int knownVersion,
                           EncodingState* e) const {
  EncoderRun& r = e->run;
  r = EncoderRun{};
  r.problem = &p;
  r.knownVersion = knownVersion;
  r.part = EncoderRun::Part::kInput;
  if (!known) return;
  // The encoder sees the depot and the known tasks only (docs/model.md#dynamic-missions):
  // they are encoded as a scenario of their own, their embeddings put back in their rows;
  // the rows of unknown tasks stay 0 (they are never feasible, so never attended to).
  sim::Scenario sub = KnownScenario(p, known->data(), &r.rows);
  r.dynamic = true;
  if (r.rows.empty()) r.part = EncoderRun::Part::kPrecompute;  // nothing known: all rows 0
  else r.known = std::make_unique<const sim::Problem>(std::move(sub), p.rules());
}

bool NetworkImpl::EncodeStep(EncodingCore* encoding) const {
  EncodingState& e = static_cast<EncodingState&>(*encoding);
  EncoderRun& r = e.run;
  using Part = EncoderRun::Part;
  const bool attention = cfg.kind == ModelKind::kAm && !layers.empty();
  // This step's rows of the current part.
  const int n = static_cast<int>(r.h.rows()), r0 = r.row, r1 = r0 + std::min(n - r0, kStepRows);
  // Moves to the next block of rows; true (back at row 0) once the part is done.
  auto next = [&]() {
    r.row = r1 < n ? r1 : 0;
    return r1 >= n;
  };
  switch (r.part) {
    case Part::kInput:
      r.h = InputEmbeddings(r.known ? *r.known : *r.problem, &r.x);
      r.part = attention ? Part::kProject : Part::kPrecompute;
#if defined(__wasm_simd128__)
      if (cfg.kind == ModelKind::kCam) r.part = Part::kEmbed;
#endif
      return false;
    case Part::kEmbed: {
      // The web's CAM: a block of task rows a step (r.x holds what W_f multiplies).
      const int tasks = static_cast<int>(r.x.rows()), t1 = r0 + std::min(tasks - r0, kStepRows);
      CamOutputRows(r.x, r0, t1, &r.h);
      r.row = t1 < tasks ? t1 : 0;
      if (t1 >= tasks) r.part = Part::kPrecompute, r.x = Mat();
      return false;
    }
    case Part::kProject: {
      // h = BN(h + MHA(h)); h = BN(h + FF(h)), in steps of kStepRows rows each: Q K V,
      // each head, W_o and FF1, FF2. Every row's arithmetic is the same in any block.
      const AttentionLayer& l = layers[static_cast<size_t>(r.layer)];
      if (r.row == 0) {
        r.q.resize(n, cfg.embed), r.k.resize(n, cfg.embed), r.v.resize(n, cfg.embed);
        r.cat.resize(n, cfg.embed), r.x.resize(n, cfg.embed), r.hidden.resize(n, l.ff1.w.rows());
      }
      l.wq.RowsInto(r.h, r0, r1, &r.q), l.wk.RowsInto(r.h, r0, r1, &r.k), l.wv.RowsInto(r.h, r0, r1, &r.v);
      if (next()) r.part = Part::kHead, r.head = 0;
      return false;
    }
    case Part::kHead:
      AttentionHead(r, r.head, r0, r1, &r.cat);
      if (next() && ++r.head == cfg.heads) r.part = Part::kFeedForward;
      return false;
    case Part::kFeedForward: {
      const AttentionLayer& l = layers[static_cast<size_t>(r.layer)];
      ResidualNorm(l.wo, r.cat, r.h, l.bn1, r0, r1, &r.x);
      l.ff1.RowsInto(r.x, r0, r1, &r.hidden);
      r.hidden.middleRows(r0, r1 - r0) = r.hidden.middleRows(r0, r1 - r0).cwiseMax(0.0f);
      if (next()) r.part = Part::kOutput;
      return false;
    }
    case Part::kOutput: {
      const AttentionLayer& l = layers[static_cast<size_t>(r.layer)];
      ResidualNorm(l.ff2, r.hidden, r.x, l.bn2, r0, r1, &r.h);
      if (next()) r.part = ++r.layer < static_cast<int>(layers.size()) ? Part::kProject : Part::kPrecompute;
      return false;
    }
    case Part::kPrecompute: {
      // The run's matrices go as the encoding is made (they are the encoder's peak memory).
      EncoderRun done = std::move(r);
      r = EncoderRun{};
      if (!done.dynamic) {
        Precompute(*done.problem, done.h.data(), nullptr, &e);
      } else {
        const int d = cfg.embed;
        Mat h = Mat::Zero(done.problem->NumNodes(), d);
        Vec mean = Vec::Zero(d);
        if (!done.rows.empty()) {
          h.row(0) = done.h.row(0);
          for (size_t i = 0; i < done.rows.size(); ++i) h.row(done.rows[i]) = done.h.row(static_cast<Eigen::Index>(i) + 1);
          mean = done.h.colwise().mean().transpose();
        }
        Precompute(*done.problem, h.data(), mean.data(), &e);
        e.knownVersion = done.knownVersion;
      }
      return e.run.part == Part::kDone;
    }
    case Part::kKeys:
    case Part::kLogitKeys:
    case Part::kValues:
    case Part::kContext: return PrecomputeStep(&e);
    case Part::kDone: break;
  }
  throw std::logic_error("Network::EncodeStep: no encoding begun (call BeginEncode first)");
}

void NetworkImpl::EncodeFrom(const sim::Problem& p, const float* embeddings, EncodingCore* encoding) const {
  if (p.Dynamic()) {
    throw std::invalid_argument("Network::EncodeFrom: a dynamic mission's known tasks change; encode it with Encode");
  }
  EncodingState& e = static_cast<EncodingState&>(*encoding);
  e.run = EncoderRun{};
  Precompute(p, embeddings, nullptr, encoding);
  while (!PrecomputeStep(&e)) {
  }
}

void NetworkImpl::Precompute(const sim::Problem& p, const float* h, const float* meanData, EncodingCore* encoding) const {
  const NetworkImpl& m = *this;
  EncodingState& e = static_cast<EncodingState&>(*encoding);
  const int d = m.cfg.embed;
  e.h = ConstMap(h, p.NumNodes(), d);
  // The mean over every row (static missions), or over the encoded ones (dynamic).
  const Vec mean = meanData ? Vec(Eigen::Map<const Vec>(meanData, d)) : Vec(e.h.colwise().mean().transpose());
  e.knownVersion = -1;
  e.inTime.Reset();
  e.live.Reset();
  if (m.cfg.dynamic != DynamicKind::kNone) e.nodeFeatures = NodeFeatures(p);
  // Kool's precomputation: fixed context from the mean embedding; glimpse keys, values
  // and logit keys from one projection of every node.
  e.fixedQuery = m.fixed.w * mean;
#if defined(__wasm_simd128__)
  // The keys straight into their feature-major layout: K^T = W_k h^T, with h^T padded
  // with zero columns; the values node-major, h W_v^T.
  // The products follow in steps (PrecomputeStep): blocks of rows, as the encoder's.
  e.nodes = static_cast<int>(e.h.rows());
  e.stride = RoundUp(e.nodes);
  e.run.ht.assign(static_cast<size_t>(d) * e.stride, 0.0f);
  Transpose(e.h.data(), e.nodes, d, e.run.ht.data(), e.stride);
  e.keys.resize(static_cast<size_t>(d) * e.stride);
  e.logitKeys.resize(static_cast<size_t>(d) * e.stride);
  e.values.resize(e.nodes, d);
  e.ctxRows.resize(e.nodes, m.ctxH.rows());
  e.run.part = EncoderRun::Part::kKeys;
  e.run.row = 0;
#else
  const Mat kvl = m.node.Rows(e.h);
  e.nodes = static_cast<int>(kvl.rows());
  e.stride = (e.nodes + kBlock - 1) / kBlock * kBlock;
  e.keys.assign(static_cast<size_t>(d) * e.stride, 0.0f);
  e.logitKeys.assign(static_cast<size_t>(d) * e.stride, 0.0f);
  for (int j = 0; j < e.nodes; ++j) {
    for (int c = 0; c < d; ++c) {
      e.keys[static_cast<size_t>(c) * e.stride + j] = kvl(j, c);
      e.logitKeys[static_cast<size_t>(c) * e.stride + j] = kvl(j, 2 * d + c);
    }
  }
  e.values = kvl.middleCols(d, d);
  TimesTransposed(e.h, m.ctxH, &e.ctxRows);
#endif
}

bool NetworkImpl::PrecomputeStep(EncodingState* encoding) const {
#if defined(__wasm_simd128__)
  // Glimpse keys, logit keys (kStepRows / 4 features a step: each spans every node),
  // values and the context rows (kStepRows nodes a step).
  EncodingState& e = *encoding;
  EncoderRun& r = e.run;
  const int d = cfg.embed;
  const float* w = node.w.data();  // [3D, D]: keys, values, logit keys
  using Part = EncoderRun::Part;
  const bool features = r.part == Part::kKeys || r.part == Part::kLogitKeys;
  const int n = features ? d : e.nodes, r0 = r.row, r1 = r0 + std::min(n - r0, features ? kStepRows / 4 : kStepRows);
  switch (r.part) {
    case Part::kKeys:
    case Part::kLogitKeys: {
      const float* wk = w + (r.part == Part::kKeys ? 0 : static_cast<size_t>(2) * d * d) + static_cast<size_t>(r0) * d;
      float* out = (r.part == Part::kKeys ? e.keys.data() : e.logitKeys.data()) + static_cast<size_t>(r0) * e.stride;
      Gemm(r1 - r0, e.stride, d, wk, d, r.ht.data(), e.stride, out, e.stride);
      break;
    }
    case Part::kValues:
      TimesTransposedSimd(e.h.data() + static_cast<size_t>(r0) * d, r1 - r0, d, w + static_cast<size_t>(d) * d, d,
                          e.values.data() + static_cast<size_t>(r0) * d);
      break;
    case Part::kContext: {
      const int out = static_cast<int>(ctxH.rows());
      TimesTransposedSimd(e.h.data() + static_cast<size_t>(r0) * d, r1 - r0, d, ctxH.data(), out,
                          e.ctxRows.data() + static_cast<size_t>(r0) * out);
      break;
    }
    default: throw std::logic_error("Network: no precomputation under way");
  }
  r.row = r1 < n ? r1 : 0;
  if (r1 < n) return false;
  if (r.part != Part::kContext) {
    r.part = static_cast<Part>(static_cast<int>(r.part) + 1);
    return false;
  }
  r = EncoderRun{};
#endif
  (void)encoding;
  return true;
}

void NetworkImpl::LogProbs(const sim::Mission& mission, EncodingCore* encoding, std::vector<float>* logProbs) const {
  const NetworkImpl& m = *this;
  EncodingState& e = static_cast<EncodingState&>(*encoding);
  const ModelConfig& c = m.cfg;
  const int d = c.embed, heads = c.heads, dk = d / heads;
  if (e.run.part != EncoderRun::Part::kDone || e.nodes != mission.problem().NumNodes() || e.h.cols() != d) {
    throw std::logic_error("Network::LogProbs: the encoding is not of this mission's problem (call Encode first)");
  }
  if (mission.problem().Dynamic() && e.knownVersion != mission.KnownVersion()) {
    // A task was released since the encoding: encode the known tasks again.
    std::vector<uint8_t> known(static_cast<size_t>(mission.problem().NumNodes()), 1);
    for (int k = 1; k < mission.problem().NumNodes(); ++k) known[k] = mission.Known(k);
    StartRun(mission.problem(), &known, mission.KnownVersion(), &e);
    while (!EncodeStep(&e)) {
    }
  }
  DecisionFeatures& f = e.features;
  ComputeDecisionFeatures(mission, c, &f);
  e.actions.Compute(mission, c.actions);

  // Query: fixed part + W_ctx [own | h[current] | rest]. Every product goes into a
  // preallocated vector (noalias), so a decision allocates nothing once warmed up.
  Vec& q = e.query;
  q = e.fixedQuery + e.ctxRows.row(f.current).transpose();
#if defined(__wasm_simd128__)
  // q += [ctxOwn | ctxRest (| fleet)] x for x = [own | rest (| hats)], a column of ctxT per input.
  std::vector<float>& x = e.ctxInput;
  x.assign(f.own, f.own + kOwnFeatures);
  if (c.context == ContextKind::kPaper) {
    x.insert(x.end(), f.robots.begin(), f.robots.end());
  } else {
    const int others = static_cast<int>(f.others.size() / kOtherFeatures);
    e.pooled.setZero(d);
    if (others > 0) {
      e.otherRows.resize(others, d);
      TimesTransposedSimd(f.others.data(), others, kOtherFeatures, m.other.w.data(), d, e.otherRows.data());
      e.otherRows.rowwise() += m.other.b.transpose();
      e.pooled.noalias() = e.otherRows.cwiseMax(0.0f).colwise().mean().transpose();
    }
    x.insert(x.end(), e.pooled.data(), e.pooled.data() + d);
    x.push_back(f.robots[0]);
    if (c.fleet == FleetCode::kHat) {
      x.resize(x.size() + kFleetCodes);
      FleetHats(mission.NumRobots(), x.data() + x.size() - kFleetCodes);
    }
  }
  AddColumns(m.ctxT.data(), d, static_cast<int>(x.size()), x.data(), q.data());
#else
  q.noalias() += m.ctxOwn * Eigen::Map<const Vec>(f.own, kOwnFeatures);
  if (c.context == ContextKind::kPaper) {
    q.noalias() += m.ctxRest * Eigen::Map<const Vec>(f.robots.data(), static_cast<Eigen::Index>(f.robots.size()));
  } else {
    const Eigen::Index others = static_cast<Eigen::Index>(f.others.size() / kOtherFeatures);
    e.pooled.setZero(d);
    if (others > 0) {
      const ConstMap o(f.others.data(), others, kOtherFeatures);
      e.otherRows.noalias() = o * m.other.w.transpose();
      e.otherRows.rowwise() += m.other.b.transpose();
      e.pooled.noalias() = e.otherRows.cwiseMax(0.0f).colwise().mean().transpose();
    }
    q.noalias() += m.ctxRest.leftCols(d) * e.pooled;
    q += m.ctxRest.col(d) * f.robots[0];
    if (c.fleet == FleetCode::kHat) {
      std::array<float, kFleetCodes> hats;
      FleetHats(mission.NumRobots(), hats.data());
      q.noalias() += m.fleet * Eigen::Map<const Vec>(hats.data(), kFleetCodes);
    }
  }
#endif

  // Glimpse: per head softmax(q_h . K_h / sqrt(dk)) V_h over the feasible nodes, then
  // W_out. Infeasible (and padding) nodes get -inf through `penalty`.
  const int nodes = e.nodes, stride = e.stride;
  const uint8_t* mask = e.actions.Mask();
  const sim::NodeSpan feasible = e.actions.Nodes();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const float glimpseNorm = 1.0f / std::sqrt(static_cast<float>(dk));
  // The decoder's features in their columns (config.h): distance and slack, then the
  // rival flag, the last-chance flag and the cover fraction.
  const DynamicFeatureSet named = FeaturesOf(c.dynamic);
  const int features = named.Columns();
  const bool dynamic = named.Any(), rivals = named.rival, last = named.lastChance, cover = named.cover;
  // Flag features, padded to stride with 0; left empty (Rivals(), LastChance() nullptr)
  // when the decoder has none.
  // The cover and last-chance flags count the other robots in time from counts kept
  // across decisions (RobotsInTime: O(N) per decision instead of O(N R)).
  if (cover || last || rivals) e.inTime.Update(mission);
  auto flags = [&](bool wanted, auto compute, Floats* v) {
    if (!wanted) return v->clear();
    v->assign(static_cast<size_t>(stride), 0.0f);
    compute(v->data());
  };
  flags(rivals, [&](float* out) { RivalFeatures(mission, e.inTime, mask, out); }, &e.rival);
  flags(cover, [&](float* out) { CoverFeatures(mission, e.inTime, mask, out); }, &e.cover);
  if (cover) {
    // The last-chance flag is the cover fraction's 1 (no other robot in time): read it off.
    e.last.resize(static_cast<size_t>(stride));
    for (int j = 0; j < stride; ++j) e.last[j] = e.cover[j] == 1.0f ? 1.0f : 0.0f;
  } else {
    flags(last, [&](float* out) { LastChanceFeatures(mission, e.inTime, mask, out); }, &e.last);
  }
  const int count = static_cast<int>(feasible.size());
  const float *distance = e.distance.data(), *slack = e.slack.data(), *rival = e.rival.data(), *lastChance = e.last.data(),
              *coverFraction = e.cover.data();
  const float** dynamicColumns[kMaxDynamicFeatures] = {&distance, &slack, &rival, &lastChance, &coverFraction};
  // The kernels below run over the live columns (LiveColumns: the depot and the active
  // tasks, kept across decisions; 94 of 201 nodes on average in greedy CAM missions on the
  // authors' 200-task set). Natively, a decision with few feasible nodes (late in a
  // mission; 37 % of the decisions of EDF's greedy missions there have fewer than 32)
  // runs over a compact copy of just theirs. Feasible node i is in column
  // feasibleColumn[i] either way, and the arithmetic per node is the same in any column.
#if defined(__wasm_simd128__)
  const bool compact = false;
#else
  constexpr int kCompactNodes = 2 * kBlock;  // at most this many feasible nodes
  const bool compact = count > 0 && count <= kCompactNodes && RoundUp(count) < stride;
#endif
  if (compact) {
    e.few.Update(feasible, e.keys.data(), e.logitKeys.data(), d, stride);
  } else {
    e.live.Update(mission, feasible, e.keys.data(), e.logitKeys.data(), e.values.data(), d, stride);
  }
  const int width = compact ? e.few.Width() : e.live.Width();
  const float* keys = compact ? e.few.Keys() : e.live.Keys();
  const float* logitKeys = compact ? e.few.LogitKeys() : e.live.LogitKeys();
  const float* penalty = compact ? e.few.Penalty() : e.live.Penalty(mask);
  const int* feasibleColumn = compact ? e.few.Columns() : e.live.FeasibleColumns();
  if (dynamic) {
    // Distance and slack straight in the columns; the flags (node-indexed, as the
    // trainer reads them) gathered.
    e.distance.resize(static_cast<size_t>(width));
    e.slack.resize(static_cast<size_t>(width));
    DynamicFeaturesAt(e.nodeFeatures.data(), compact ? feasible.first : e.live.Nodes(), compact ? count : e.live.Used(),
                      width, f.current, f.own[0], e.distance.data(), e.slack.data());
    distance = e.distance.data();
    slack = e.slack.data();
  }
  for (int i = 2; i < features; ++i) {
    Floats& to = e.columnFeatures[i];
    const float* from = *dynamicColumns[i];
    *dynamicColumns[i] = compact ? e.few.Gather(from, stride, &to) : e.live.Gather(from, 1, stride, 0.0f, &to);
  }

  // Per node, the dynamic features' share of a key: sum over features of c[i] * feature_i.
  // The coefficients c = W^T x of a D x F map W, one dot product per feature.
  using DynCoeffs = std::array<float, kMaxDynamicFeatures>;
  auto coefficients = [&](const Mat& w, Eigen::Index row0, Eigen::Index rows, const Vec& x, Eigen::Index x0, float scale) {
    DynCoeffs cf{};
    for (int i = 0; i < features; ++i) cf[i] = scale * w.col(i).segment(row0, rows).dot(x.segment(x0, rows));
    return cf;
  };
  auto addDynamic = [&](const DynCoeffs& cf, Eigen::Map<Eigen::ArrayXf>& row) {
    row += cf[0] * Eigen::Map<const Eigen::ArrayXf>(distance, width) + cf[1] * Eigen::Map<const Eigen::ArrayXf>(slack, width);
    if (rivals) row += cf[2] * Eigen::Map<const Eigen::ArrayXf>(rival, width);
    if (last) row += cf[3] * Eigen::Map<const Eigen::ArrayXf>(lastChance, width);
    if (cover) row += cf[4] * Eigen::Map<const Eigen::ArrayXf>(coverFraction, width);
  };
  e.compat.resize(static_cast<size_t>(heads) * width);
#if defined(__wasm_simd128__)
  for (int hd = 0; hd < heads; ++hd) {
    float* row = e.compat.data() + static_cast<size_t>(hd) * width;
    ProjectBlocks<kBlock>(keys + static_cast<size_t>(hd) * dk * width, width, q.data() + hd * dk, dk, glimpseNorm, penalty, row);
    if (dynamic) {
      Eigen::Map<Eigen::ArrayXf> a(row, width);
      addDynamic(coefficients(m.dynGlimpse, hd * dk, dk, q, hd * dk, glimpseNorm), a);
    }
    ExpShifted(row, width, MaxOf(row, width));
    Divide(row, width, SumAt(row, feasibleColumn, count));
  }
  // heads_h = sum over feasible j of a_h[j] V_h[j], then glimpse = W_out heads.
  e.heads.resize(d);
  for (int hd = 0; hd < heads; ++hd) {
    WeightedValuesSimd(e.values.data(), d, e.compat.data() + static_cast<size_t>(hd) * width, feasible.first,
                       feasibleColumn, count, hd * dk, dk, e.heads.data() + hd * dk);
  }
  e.glimpse.setZero(d);
  AddColumns(m.outT.data(), d, d, e.heads.data(), e.glimpse.data());
#else
  const bool fixedShape = heads == 8 && dk == 16;  // the default: kernels with registers for every head
  if (fixedShape) {
    CompatFixed<kBlock, 8, 16>(keys, width, q.data(), glimpseNorm, penalty, e.compat.data());
  }
  for (int hd = 0; hd < heads; ++hd) {
    float* row = e.compat.data() + static_cast<size_t>(hd) * width;
    if (!fixedShape) {
      ProjectTiles<kBlock>(keys + static_cast<size_t>(hd) * dk * kBlock, width, d * kBlock, q.data() + hd * dk, dk, glimpseNorm,
                           penalty, row);
    }
    Eigen::Map<Eigen::ArrayXf> a(row, width);
    if (dynamic) {
      // Keys K_j + A [distance_j, slack_j(, rival_j(, last_j(, cover_j)))]: q_h . A_h [...] / sqrt(dk) more.
      const DynCoeffs cq = coefficients(m.dynGlimpse, hd * dk, dk, q, hd * dk, glimpseNorm);
      addDynamic(cq, a);
    }
    a -= a.maxCoeff();
    Exp(row, width);
    a /= SumAt(row, feasibleColumn, count);
  }
  // heads_h = sum over feasible j of a_h[j] V_h[j]
  e.heads.resize(d);
  if (fixedShape) {
    // The values of the live columns are in column order; a compact decision's in the
    // encoding's rows.
    const float* values = compact ? e.values.data() : e.live.Values();
    const int* valueRow = compact ? feasible.first : feasibleColumn;
    WeightedValuesFixed<8, 16>(values, valueRow, e.compat.data(), width, feasibleColumn, count, e.heads.data());
  } else {
    e.heads.setZero();
    for (int hd = 0; hd < heads; ++hd) {
      const float* a = e.compat.data() + static_cast<size_t>(hd) * width;
      auto acc = e.heads.segment(hd * dk, dk);
      for (int i = 0; i < count; ++i) {
        const int j = feasible[i];
        acc += a[feasibleColumn[i]] * Eigen::Map<const Vec>(e.values.row(j).data() + hd * dk, dk);
      }
    }
  }
  e.glimpse.noalias() = m.out.w * e.heads;
#endif

  // Logits: C tanh(g . K_logit / sqrt(D)), log-softmax over the feasible nodes.
  e.logits.resize(static_cast<size_t>(width));
#if defined(__wasm_simd128__)
  ProjectBlocks<kBlock>(logitKeys, width, e.glimpse.data(), d, 1.0f / std::sqrt(static_cast<float>(d)), nullptr, e.logits.data());
#else
  ProjectTiles<kBlock>(logitKeys, width, d * kBlock, e.glimpse.data(), d, 1.0f / std::sqrt(static_cast<float>(d)), nullptr,
                       e.logits.data());
#endif
  Eigen::Map<Eigen::ArrayXf> u(e.logits.data(), width);
  if (dynamic) {
    const DynCoeffs cg = coefficients(m.dynLogit, 0, d, e.glimpse, 0, 1.0f / std::sqrt(static_cast<float>(d)));
    addDynamic(cg, u);
  }
  Tanh(e.logits.data(), width);
#if defined(__wasm_simd128__)
  ScaleAdd(e.logits.data(), width, static_cast<float>(c.tanhClip), penalty);
  const float maxLogit = MaxOf(e.logits.data(), width);
  e.expScratch.assign(e.logits.begin(), e.logits.end());
  ExpShifted(e.expScratch.data(), width, maxLogit);
  const float logSum = maxLogit + std::log(SumAt(e.expScratch.data(), feasibleColumn, count));
  logProbs->assign(static_cast<size_t>(nodes), -kInf);
  for (int i = 0; i < count; ++i) (*logProbs)[feasible[i]] = u[feasibleColumn[i]] - logSum;
#else
  u = static_cast<float>(c.tanhClip) * u + Eigen::Map<const Eigen::ArrayXf>(penalty, width);
  const float maxLogit = u.maxCoeff();
  e.expScratch.resize(static_cast<size_t>(width));
  Eigen::Map<Eigen::ArrayXf> shifted(e.expScratch.data(), width);
  shifted = u - maxLogit;
  Exp(e.expScratch.data(), width);
  const float logSum = maxLogit + std::log(SumAt(e.expScratch.data(), feasibleColumn, count));
  logProbs->assign(static_cast<size_t>(nodes), -kInf);
  for (int i = 0; i < count; ++i) (*logProbs)[feasible[i]] = u[feasibleColumn[i]] - logSum;
#endif
}

}  // namespace

const NetworkKernels& Kernels() {
  static const NetworkKernels kernels{
      [](const WeightFile& weights) -> std::unique_ptr<NetworkCore> { return std::make_unique<NetworkImpl>(weights); },
      []() -> std::unique_ptr<EncodingCore> { return std::make_unique<EncodingState>(); }};
  return kernels;
}

}  // namespace mrta::infer::MRTA_ISA_NAMESPACE
