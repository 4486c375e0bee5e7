#include "mrta/eval/evaluate.h"

#include <atomic>
#include <chrono>

#include "mrta/eval/parallel.h"

namespace mrta::eval {

std::vector<sim::MissionRecord> EvaluatePolicy(const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                                               const sim::Policy& policy, uint64_t seed, int threads,
                                               DecisionRecord decisions, const std::function<void(int, int)>& progress) {
  const int total = static_cast<int>(problems.size());
  std::vector<sim::MissionRecord> records(total);
  std::atomic<int> done{0};
  ParallelWorkers(total, threads, [&](int, const NextIndex& next) {
    std::unique_ptr<sim::Policy> mine = policy.Clone();
    for (int i = next(); i >= 0; i = next()) {
      sim::Mission mission(problems[i]);
      sim::Rng rng = sim::Rng::ForStream(seed, static_cast<uint64_t>(i));
      const auto t0 = std::chrono::steady_clock::now();
      records[i].outcome = sim::FlyMission(mission, *mine, rng);
      const auto t1 = std::chrono::steady_clock::now();
      records[i].wallMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
      if (decisions == DecisionRecord::kKeep) records[i].decisions = mission.Decisions();
      const int d = ++done;
      if (progress) progress(d, total);
    }
  });
  return records;
}

}  // namespace mrta::eval
