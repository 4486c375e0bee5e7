#include "rollout.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <tuple>

#include "mrta/infer/features.h"
#include "mrta/infer/policy.h"

namespace mrta::train {

namespace {

/// One mission's record before padding.
struct Record {
  std::vector<int64_t> current, actions;
  std::vector<float> own, robots, others;
  std::vector<uint8_t> feasible, rivals, last, cover;
};

}  // namespace

EncoderInputs MakeEncoderInputs(const infer::ModelConfig& cfg,
                                const std::vector<std::shared_ptr<const sim::Problem>>& problems) {
  EncoderInputs in;
  const int n = problems[0]->NumNodes();
  in.neighbours = cfg.kind == infer::ModelKind::kCam ? infer::EffectiveNeighbours(cfg.neighbours, n - 1) : 0;
  in.nodeFeatures.reserve(problems.size() * n * 3);
  in.neighbourIds.reserve(problems.size() * (n - 1) * in.neighbours);
  for (const auto& p : problems) {
    const std::vector<float> nf = infer::NodeFeatures(*p);
    in.nodeFeatures.insert(in.nodeFeatures.end(), nf.begin(), nf.end());
    if (in.neighbours > 0) {
      const std::vector<int> nb = infer::Neighbours(*p, cfg.neighbours);
      in.neighbourIds.insert(in.neighbourIds.end(), nb.begin(), nb.end());
    }
  }
  return in;
}

RolloutBatch Rollout(const infer::Network& network, const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                     bool sample, uint64_t seed, int threads, bool record, const float* embeddings,
                     bool skipForced, const Teacher& teacher) {
  const infer::ModelConfig& cfg = network.config();
  const int b = static_cast<int>(problems.size());
  RolloutBatch out;
  out.missions = b;
  out.nodes = problems[0]->NumNodes();
  out.cost.resize(b);
  out.completed.resize(b);
  out.decisions.resize(b);
  std::vector<Record> records(record ? b : 0);

  const int dynamicFeatures = infer::DynamicFeatureCount(cfg.dynamic);  // each kind has the narrower ones'
  const bool rivals = dynamicFeatures >= 3, last = dynamicFeatures >= 4, cover = dynamicFeatures >= 5;
  std::atomic<int> next{0};
  std::atomic<int64_t> taught{0}, agreed{0};
  std::atomic<int> labelledMissions{0};
  std::atomic<int64_t> unlabelledDecisions{0};
  auto work = [&]() {
    const std::unique_ptr<sim::Policy> labeller = teacher.policy ? teacher.policy->Clone() : nullptr;
    int64_t myTaught = 0, myAgreed = 0;
    infer::DecodeOptions options;
    options.mode = sample ? infer::DecodeOptions::Mode::kSample : infer::DecodeOptions::Mode::kGreedy;
    infer::Encoding encoding;
    std::vector<float> logp;
    infer::DecisionFeatures f;
    const size_t perMission = static_cast<size_t>(problems[0]->NumNodes()) * cfg.embed;
    for (int i = next++; i < b; i = next++) {
      auto encode = [&]() {
        if (embeddings) {
          network.EncodeFrom(*problems[i], embeddings + perMission * i, &encoding);
        } else {
          network.Encode(*problems[i], &encoding);
        }
      };
      // Flies `mission` to its end with the network, choosing as `options` say.
      auto fly = [&](sim::Mission& mission, const infer::DecodeOptions& how, sim::Rng& howRng) {
        while (!mission.Done()) {
          network.LogProbs(mission, &encoding, &logp);
          mission.Step(infer::SelectNode(logp, encoding.Actions().Nodes(), how, howRng));
        }
      };
      // A teacher that labels nothing here: the batch reports the greedy mission.
      auto leaveUnlabelled = [&](const sim::Outcome& greedy, int greedyDecisions) {
        out.cost[i] = greedy.cost;
        out.completed[i] = greedy.completed;
        out.decisions[i] = greedyDecisions;
        unlabelledDecisions += greedyDecisions;
      };
      // Self-imitation: the cheapest of the greedy and K sampled missions, as a script.
      std::vector<sim::Decision> script;
      bool rescued = false;
      int onlyDecision = -1;  // deviations: the one decision recorded
      if (teacher.deviations > 0) {
        encode();
        const infer::DecodeOptions greedyOptions;
        sim::Rng unused(0);
        // The greedy mission, keeping every decision's time and log-probabilities (the
        // nodes the network may choose there are the finite ones).
        const int n = problems[i]->NumNodes();
        sim::Mission g(problems[i]);
        std::vector<double> when;
        std::vector<float> history;  // decisions x n
        while (!g.Done()) {
          network.LogProbs(g, &encoding, &logp);
          when.push_back(g.NowH());
          history.insert(history.end(), logp.begin(), logp.begin() + n);
          g.Step(infer::SelectNode(logp, encoding.Actions().Nodes(), greedyOptions, unused));
        }
        const sim::Outcome greedy = g.Result();
        const std::vector<sim::Decision> greedyScript = g.Decisions();
        // The tasks greedy misses that some tour could reach, and the latest of their
        // deadlines: only a decision before it can save one of them.
        std::vector<int> missed;
        double horizon = 0;
        for (int k = 1; k < n; ++k) {
          if (g.TaskOutcome(k) == sim::TaskState::kMissed && g.TaskTimeH(k) > 0) {
            missed.push_back(k);
            horizon = std::max(horizon, problems[i]->DeadlineH(k));
          }
        }
        // Candidates (log-probability margin to greedy's choice, decision, node): at each
        // decision before the horizon, a missed task the network may choose there, and the
        // runner-up (the most probable other node, ties to the lower index).
        std::vector<std::tuple<float, int, int>> candidates;
        for (int d = 0; !missed.empty() && d < static_cast<int>(when.size()) && when[d] < horizon; ++d) {
          const float* lp = history.data() + static_cast<size_t>(d) * n;
          const int chosen = greedyScript[static_cast<size_t>(d)].node;
          int second = -1;
          for (int j = 0; j < n; ++j) {
            if (j != chosen && std::isfinite(lp[j]) && (second < 0 || lp[j] > lp[second])) second = j;
          }
          for (int k : missed) {
            if (k != chosen && k != second && std::isfinite(lp[k])) candidates.emplace_back(lp[chosen] - lp[k], d, k);
          }
          if (second >= 0) candidates.emplace_back(lp[chosen] - lp[second], d, second);
        }
        const size_t k = std::min(candidates.size(), static_cast<size_t>(teacher.deviations));
        std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(k), candidates.end());
        sim::Outcome bestOutcome = greedy;
        for (size_t c = 0; c < k; ++c) {
          const auto [gap, at, node] = candidates[c];
          sim::Mission trial(problems[i]);
          for (int j = 0; j < at; ++j) trial.Step(greedyScript[static_cast<size_t>(j)].node);
          trial.Step(node);
          fly(trial, greedyOptions, unused);
          const sim::Outcome o = trial.Result();
          if (o.completed > bestOutcome.completed ||
              (o.completed == bestOutcome.completed && o.completed > greedy.completed && o.cost < bestOutcome.cost)) {
            bestOutcome = o, script = trial.Decisions(), onlyDecision = at;
          }
        }
        if (onlyDecision < 0) {
          leaveUnlabelled(greedy, static_cast<int>(greedyScript.size()));
          continue;
        }
      }
      if (teacher.selfSamples > 0) {
        infer::DecodeOptions trialOptions;
        trialOptions.temperature = teacher.selfTemperature;
        const uint64_t trialSeed = seed ^ 0x5e1f5a3b1e5ULL;
        const uint64_t k1 = static_cast<uint64_t>(teacher.selfSamples) + 1;
        double bestCost = std::numeric_limits<double>::infinity();
        sim::Outcome greedy;
        int greedyDecisions = 0;
        for (int k = 0; k <= teacher.selfSamples; ++k) {
          trialOptions.mode = k == 0 ? infer::DecodeOptions::Mode::kGreedy : infer::DecodeOptions::Mode::kSample;
          sim::Rng trialRng = sim::Rng::ForStream(trialSeed, static_cast<uint64_t>(i) * k1 + k);
          sim::Mission trial(problems[i]);
          encode();
          fly(trial, trialOptions, trialRng);
          if (k == 0) greedy = trial.Result(), greedyDecisions = static_cast<int>(trial.Decisions().size());
          if (trial.Result().cost < bestCost) {
            bestCost = trial.Result().cost, script = trial.Decisions();
            rescued = trial.Result().completed > greedy.completed;
          }
        }
        if (teacher.rescuesOnly && !rescued) {
          leaveUnlabelled(greedy, greedyDecisions);
          continue;
        }
      }
      sim::Mission m(problems[i]);
      sim::Rng rng = sim::Rng::ForStream(seed, static_cast<uint64_t>(i));
      encode();
      Record* r = record ? &records[i] : nullptr;
      sim::Rng teacherRng = sim::Rng::ForStream(seed ^ 0x7eac4e7ULL, static_cast<uint64_t>(i));
      if (labeller) labeller->Begin(m, teacherRng);
      int decisions = 0;
      while (!m.Done()) {
        ++decisions;
        network.LogProbs(m, &encoding, &logp);
        const infer::ActionSet& actions = encoding.Actions();
        const bool labelled = labeller || !script.empty();
        const int label = labeller ? labeller->Choose(m, teacherRng) : labelled ? script.at(decisions - 1).node : -1;
        // A forced decision (one allowed node) has log-probability 0 and no gradient.
        const bool recorded = r && (!skipForced || actions.size() > 1) && (!labelled || actions.Mask()[label]) &&
                              (onlyDecision < 0 || decisions - 1 == onlyDecision);
        if (recorded) {
          infer::ComputeDecisionFeatures(m, cfg, &f);
          r->current.push_back(f.current);
          r->own.insert(r->own.end(), f.own, f.own + infer::kOwnFeatures);
          r->robots.insert(r->robots.end(), f.robots.begin(), f.robots.end());
          r->others.insert(r->others.end(), f.others.begin(), f.others.end());
          r->feasible.insert(r->feasible.end(), actions.Mask(), actions.Mask() + m.problem().NumNodes());
          auto keep = [&](const float* flags, std::vector<uint8_t>* to) {
            for (int j = 0; j < m.problem().NumNodes(); ++j) to->push_back(flags[j] != 0.0f);
          };
          if (rivals) keep(encoding.Rivals(), &r->rivals);
          if (last) keep(encoding.LastChance(), &r->last);
          if (cover) {
            const float* fractions = encoding.Cover();
            for (int j = 0; j < m.problem().NumNodes(); ++j) r->cover.push_back(infer::CoverCode(fractions[j]));
          }
        }
        if (labelled && recorded) {
          int best = actions.Nodes()[0];  // greedy's choice: the most probable, ties to the lower index
          for (int j : actions.Nodes()) best = logp[j] > logp[best] ? j : best;
          ++myTaught;
          myAgreed += best == label;
        }
        const int node = labelled && (teacher.flyTeacher || !script.empty())
                             ? label
                             : infer::SelectNode(logp, actions.Nodes(), options, rng);
        if (recorded) r->actions.push_back(labelled ? label : node);
        m.Step(node);
      }
      out.decisions[i] = decisions;
      out.cost[i] = m.Result().cost;
      out.completed[i] = m.Result().completed;
      if (labeller || !script.empty()) ++labelledMissions;
      if (onlyDecision >= 0) unlabelledDecisions += decisions - 1;  // only the deviation is recorded
    }
    taught += myTaught;
    agreed += myAgreed;
  };
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, b));
  std::vector<std::thread> pool;
  // An exception in a worker (a teacher that cannot fly a mission, e.g. a paper-context
  // network on another fleet size) is rethrown here, the first one, after every worker
  // has stopped: never std::terminate.
  std::exception_ptr failure;
  std::mutex failureMutex;
  auto guarded = [&]() {
    try {
      work();
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failureMutex);
      if (!failure) failure = std::current_exception();
      next = b;  // the others stop at their next mission
    }
  };
  for (int t = 1; t < threads; ++t) pool.emplace_back(guarded);
  guarded();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  out.taught = taught;
  out.labelledMissions = labelledMissions;
  out.unlabelledDecisions = unlabelledDecisions;
  out.agreed = agreed;
  if (!record) return out;

  // Pad to the longest mission.
  const int n = out.nodes;
  const int robots = problems[0]->NumRobots();
  out.robotsWidth = cfg.context == infer::ContextKind::kPaper ? 4 * robots : 1;
  out.others = cfg.context == infer::ContextKind::kPooled ? robots - 1 : 0;
  for (const Record& r : records) out.steps = std::max(out.steps, static_cast<int>(r.actions.size()));
  const size_t bt = static_cast<size_t>(b) * out.steps;
  out.current.assign(bt, 0);
  out.actions.assign(bt, 0);
  out.valid.assign(bt, 0);
  out.own.assign(bt * infer::kOwnFeatures, 0.0f);
  out.robots.assign(bt * out.robotsWidth, 0.0f);
  out.otherFeatures.assign(bt * out.others * infer::kOtherFeatures, 0.0f);
  out.feasible.assign(bt * n, 0);
  if (rivals) out.rivals.assign(bt * n, 0);
  if (last) out.last.assign(bt * n, 0);
  if (cover) out.cover.assign(bt * n, 0);
  for (int i = 0; i < b; ++i) {
    const Record& r = records[i];
    const size_t steps = r.actions.size();
    const size_t base = static_cast<size_t>(i) * out.steps;
    std::copy(r.current.begin(), r.current.end(), out.current.begin() + base);
    std::copy(r.actions.begin(), r.actions.end(), out.actions.begin() + base);
    std::fill(out.valid.begin() + base, out.valid.begin() + base + steps, 1);
    std::copy(r.own.begin(), r.own.end(), out.own.begin() + base * infer::kOwnFeatures);
    std::copy(r.robots.begin(), r.robots.end(), out.robots.begin() + base * out.robotsWidth);
    std::copy(r.others.begin(), r.others.end(), out.otherFeatures.begin() + base * out.others * infer::kOtherFeatures);
    std::copy(r.feasible.begin(), r.feasible.end(), out.feasible.begin() + base * n);
    if (rivals) std::copy(r.rivals.begin(), r.rivals.end(), out.rivals.begin() + base * n);
    if (last) std::copy(r.last.begin(), r.last.end(), out.last.begin() + base * n);
    if (cover) std::copy(r.cover.begin(), r.cover.end(), out.cover.begin() + base * n);
    for (size_t t = steps; t < static_cast<size_t>(out.steps); ++t) out.feasible[(base + t) * n] = 1;  // padding: depot
  }
  return out;
}

}  // namespace mrta::train
