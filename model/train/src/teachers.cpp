// Teachers of imitation (rollout.h): the default lesson and one-decision repairs.
#include <algorithm>
#include <cmath>
#include <tuple>

#include "mrta/infer/policy.h"
#include "rollout.h"

namespace mrta::train {

std::optional<Lesson> Teacher::Plan(const infer::Network&, const std::shared_ptr<const sim::Problem>&, infer::Encoding*,
                                    Unlabelled*) const {
  return Lesson{};
}

std::optional<Lesson> DeviationTeacher::Plan(const infer::Network& network,
                                             const std::shared_ptr<const sim::Problem>& problem,
                                             infer::Encoding* encoding, Unlabelled* unlabelled) const {
  const infer::DecodeOptions greedyOptions;
  sim::Rng unused(0);
  std::vector<float> logp;
  // Flies `mission` to its end greedily.
  auto fly = [&](sim::Mission& mission) {
    while (!mission.Done()) {
      network.LogProbs(mission, encoding, &logp);
      mission.Step(infer::SelectNode(logp, encoding->Actions().Nodes(), greedyOptions, unused));
    }
  };
  // The greedy mission, keeping every decision's time and log-probabilities (the nodes
  // the network may choose there are the finite ones).
  const int n = problem->NumNodes();
  sim::Mission g(problem);
  std::vector<double> when;
  std::vector<float> history;  // decisions x n
  while (!g.Done()) {
    network.LogProbs(g, encoding, &logp);
    when.push_back(g.NowH());
    history.insert(history.end(), logp.begin(), logp.begin() + n);
    g.Step(infer::SelectNode(logp, encoding->Actions().Nodes(), greedyOptions, unused));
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
      horizon = std::max(horizon, problem->DeadlineH(k));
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
  const size_t k = std::min(candidates.size(), static_cast<size_t>(m_candidates));
  std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(k), candidates.end());
  sim::Outcome bestOutcome = greedy;
  Lesson lesson;
  for (size_t c = 0; c < k; ++c) {
    const auto [gap, at, node] = candidates[c];
    sim::Mission trial(problem);
    for (int j = 0; j < at; ++j) trial.Step(greedyScript[static_cast<size_t>(j)].node);
    trial.Step(node);
    fly(trial);
    const sim::Outcome o = trial.Result();
    if (o.completed > bestOutcome.completed ||
        (o.completed == bestOutcome.completed && o.completed > greedy.completed && o.cost < bestOutcome.cost)) {
      bestOutcome = o, lesson.script = trial.Decisions(), lesson.onlyDecision = at;
    }
  }
  if (lesson.onlyDecision < 0) {
    *unlabelled = {greedy, static_cast<int>(greedyScript.size())};
    return std::nullopt;
  }
  return lesson;
}

}  // namespace mrta::train
