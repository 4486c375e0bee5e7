// The budget sweep of search.h: one anytime search per mission, read at each budget.
#include <atomic>
#include <stdexcept>

#include "mrta/eval/parallel.h"
#include "mrta/infer/search.h"
#include "mrta/sim/rng.h"

namespace mrta::infer {

std::vector<std::vector<BudgetPoint>> SweepBudgets(const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                                                   const Guide& guide, SearchOptions options,
                                                   const std::vector<double>& budgets, uint64_t seed, int threads,
                                                   const std::function<void(int, int)>& progress) {
  for (size_t b = 0; b < budgets.size(); ++b) {
    if (!(budgets[b] > 0) || (b > 0 && budgets[b] <= budgets[b - 1])) {
      throw std::invalid_argument("budgets must be positive and ascending");
    }
  }
  if (budgets.empty()) throw std::invalid_argument("no budget given");
  for (const auto& problem : problems) {
    // One search of the whole mission would fly its future; the search policy re-plans.
    if (problem->Dynamic()) {
      throw std::invalid_argument("a budget sweep searches static missions only; fly a dynamic one with "
                                  "-p SPEC,search=Ns, which re-plans at each release or loss");
    }
  }
  options.budget.kind = SearchBudget::Kind::kSeconds;
  options.budget.seconds = budgets.back();
  const int total = static_cast<int>(problems.size());
  std::vector<std::vector<BudgetPoint>> out(problems.size());
  std::atomic<int> done{0};
  eval::ParallelWorkers(total, threads, [&](int, const eval::NextIndex& next) {
    for (int i = next(); i >= 0; i = next()) {
      sim::Rng rng = sim::Rng::ForStream(seed, static_cast<uint64_t>(i));
      Search search(problems[i], guide, options, rng.Bits());
      for (double budget : budgets) {
        search.RunUntil(budget);
        out[i].push_back({search.Best().outcome, search.Rollouts(), search.Seconds()});
      }
      const int d = ++done;
      if (progress) progress(d, total);
    }
  });
  return out;
}

}  // namespace mrta::infer
