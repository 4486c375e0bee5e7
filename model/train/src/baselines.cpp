// REINFORCE baselines (baselines.h).
#include "baselines.h"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>

#include "mrta/eval/statistics.h"
#include "problems.h"

namespace mrta::train {

double PairedPValue(const std::vector<double>& candidate, const std::vector<double>& baseline) {
  const double t = eval::PairedT(candidate, baseline);
  if (std::isinf(t) || candidate == baseline) return t < 0 ? 0.0 : 1.0;  // a constant difference (or none)
  return boost::math::cdf(boost::math::students_t(static_cast<double>(candidate.size() - 1)), t);
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The greedy rollout of a frozen policy.
class RolloutBaseline final : public Baseline {
 public:
  RolloutBaseline(const TrainConfig& config, const infer::WeightFile& initial, int threads, Communicator* comm)
      : m_cfg(config), m_threads(threads), m_comm(comm) {
    m_state.policy = initial;
  }

  std::vector<double> Eval(const ProblemList& problems, const RolloutBatch&, int) override {
    RolloutOptions greedy;
    greedy.threads = m_threads;
    return Rollout(infer::Network(m_state.policy), problems, greedy).cost;
  }

  void EpochCallback(const infer::WeightFile& candidate, int, EpochMetrics* m) override {
    const std::vector<double> cand = CandidateCosts(candidate);
    // The baseline's greedy costs on its set are kept while neither changes (as Kool's
    // RolloutBaseline keeps bl_vals): greedy missions are deterministic. Not saved: a
    // resumed run flies them again, to the same values.
    if (m_testGeneration != m_state.generation) {
      m_testCosts = FlyGreedy(infer::Network(m_state.policy), TestSet(), m_threads, m_comm).costs;
      m_testGeneration = m_state.generation;
    }
    m->candidateCost = Mean(cand);
    m->baselineCost = Mean(m_testCosts);
    m->pValue = PairedPValue(cand, m_testCosts);
    m->baselineReplaced = m->candidateCost < m->baselineCost && m->pValue < m_cfg.baselinePValue;
    if (m->baselineReplaced) Take(candidate);
  }

  /// The candidate's greedy costs on the current test set.
  std::vector<double> CandidateCosts(const infer::WeightFile& candidate) const {
    return FlyGreedy(infer::Network(candidate), TestSet(), m_threads, m_comm).costs;
  }
  /// The candidate becomes the rollout policy; the test set is redrawn.
  void Take(const infer::WeightFile& candidate) {
    m_state.policy = candidate;
    ++m_state.generation;
  }

  BaselineState State() const override { return m_state; }
  void Restore(const BaselineState& state) override { m_state = state; }
  Communicator* comm() const { return m_comm; }

 private:
  std::vector<ProblemList> TestSet() const {
    const int generation = m_state.generation;
    return MakeSet(m_cfg, m_cfg.baselineInstances, [&](int part) { return BaselineStream(generation, part); });
  }

  const TrainConfig& m_cfg;
  int m_threads;
  Communicator* m_comm;
  BaselineState m_state;
  std::vector<double> m_testCosts;
  int m_testGeneration = -1;
};

/// Epoch 0: the exponential average of the step costs; then the rollout baseline.
class WarmupBaseline final : public Baseline {
 public:
  WarmupBaseline(std::unique_ptr<RolloutBaseline> inner, double beta) : m_inner(std::move(inner)), m_beta(beta) {}

  std::vector<double> Eval(const ProblemList& problems, const RolloutBatch& sampled, int epoch) override {
    if (epoch > 0) return m_inner->Eval(problems, sampled, epoch);
    // The whole step's mean: every rank's missions, in order.
    const double mean = Mean(GatherAll(m_inner->comm(), sampled.cost));
    m_ema = m_ready ? m_beta * m_ema + (1 - m_beta) * mean : mean;
    m_ready = true;
    return std::vector<double>(sampled.cost.size(), m_ema);
  }

  void EpochCallback(const infer::WeightFile& candidate, int epoch, EpochMetrics* m) override {
    if (epoch > 0) return m_inner->EpochCallback(candidate, epoch, m);
    // The warm-up epoch ends with the first rollout baseline.
    m->candidateCost = Mean(m_inner->CandidateCosts(candidate));
    m->baselineCost = kNaN;
    m->pValue = 1.0;
    m->baselineReplaced = true;
    m_inner->Take(candidate);
  }

  BaselineState State() const override {
    BaselineState s = m_inner->State();
    s.ema = m_ema;
    s.emaReady = m_ready;
    return s;
  }
  void Restore(const BaselineState& state) override {
    m_inner->Restore(state);
    m_ema = state.ema;
    m_ready = state.emaReady;
  }

 private:
  std::unique_ptr<RolloutBaseline> m_inner;
  double m_beta;
  double m_ema = 0.0;
  bool m_ready = false;
};

/// The mean cost of the same instance's other samples; the rollout test for the log.
class LeaveOneOutBaseline final : public Baseline {
 public:
  LeaveOneOutBaseline(std::unique_ptr<RolloutBaseline> inner, int samples) : m_inner(std::move(inner)), m_samples(samples) {}

  std::vector<double> Eval(const ProblemList&, const RolloutBatch& sampled, int) override {
    const std::vector<double>& cost = sampled.cost;
    std::vector<double> base(cost.size());
    for (size_t i = 0; i + m_samples <= cost.size(); i += m_samples) {
      double sum = 0;
      for (int s = 0; s < m_samples; ++s) sum += cost[i + s];
      for (int s = 0; s < m_samples; ++s) base[i + s] = (sum - cost[i + s]) / (m_samples - 1);
    }
    return base;
  }
  void EpochCallback(const infer::WeightFile& candidate, int epoch, EpochMetrics* m) override {
    m_inner->EpochCallback(candidate, epoch, m);
  }
  BaselineState State() const override { return m_inner->State(); }
  void Restore(const BaselineState& state) override { m_inner->Restore(state); }

 private:
  std::unique_ptr<RolloutBaseline> m_inner;
  int m_samples;
};

}  // namespace

std::unique_ptr<Baseline> MakeBaseline(const TrainConfig& config, const infer::WeightFile& initial, int threads,
                                       Communicator* comm) {
  auto rollout = std::make_unique<RolloutBaseline>(config, initial, threads, comm);
  if (config.samples > 1) return std::make_unique<LeaveOneOutBaseline>(std::move(rollout), config.samples);
  if (config.warmup) return std::make_unique<WarmupBaseline>(std::move(rollout), config.warmupBeta);
  return rollout;
}

}  // namespace mrta::train
