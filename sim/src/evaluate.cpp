#include "mrta/sim/evaluate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace mrta::sim {

Outcome FlyMission(Mission& mission, Policy& policy, Rng& rng) {
  mission.Reset();
  policy.Begin(mission, rng);
  while (!mission.Done()) mission.Step(policy.Choose(mission, rng));
  return mission.Result();
}

std::vector<MissionRecord> EvaluatePolicy(
    const std::vector<std::shared_ptr<const Problem>>& problems, const Policy& policy,
    uint64_t seed, int threads, bool keepDecisions, const std::function<void(int, int)>& progress) {
  const int total = static_cast<int>(problems.size());
  std::vector<MissionRecord> records(total);
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, total));

  std::atomic<int> next{0}, done{0};
  std::exception_ptr failure;
  std::mutex failureMutex;
  auto work = [&]() {
    std::unique_ptr<Policy> mine = policy.Clone();
    for (int i = next++; i < total; i = next++) {
      try {
        Mission mission(problems[i]);
        Rng rng = Rng::ForStream(seed, static_cast<uint64_t>(i));
        const auto t0 = std::chrono::steady_clock::now();
        records[i].outcome = FlyMission(mission, *mine, rng);
        const auto t1 = std::chrono::steady_clock::now();
        records[i].wallMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
        if (keepDecisions) records[i].decisions = mission.Decisions();
      } catch (...) {
        std::lock_guard<std::mutex> lock(failureMutex);
        if (!failure) failure = std::current_exception();
        next = total;
      }
      const int d = ++done;
      if (progress) progress(d, total);
    }
  };
  if (threads == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
  }
  if (failure) std::rethrow_exception(failure);
  return records;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lo + hi);
}

Summary Summarize(const std::vector<MissionRecord>& records) {
  Summary s;
  s.missions = static_cast<int>(records.size());
  if (records.empty()) return s;
  std::vector<double> costs;
  costs.reserve(records.size());
  for (const MissionRecord& r : records) {
    const Outcome& o = r.outcome;
    costs.push_back(o.cost);
    s.meanCost += o.cost;
    s.meanCompletionPct += 100.0 * o.completed / o.tasks;
    s.fullyCompleted += o.completed == o.tasks;
    s.meanDistanceKm += o.distanceKm;
    s.meanDecisions += o.decisions;
    s.meanWallMs += r.wallMs;
  }
  const double n = static_cast<double>(records.size());
  s.meanCost /= n;
  s.meanCompletionPct /= n;
  s.meanDistanceKm /= n;
  s.meanDecisions /= n;
  s.meanWallMs /= n;
  s.medianCost = Median(std::move(costs));
  return s;
}

double PairedT(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 2) {
    throw std::invalid_argument("PairedT: needs two equal-sized samples of at least 2 (" + std::to_string(a.size()) +
                                " and " + std::to_string(b.size()) + ")");
  }
  const size_t n = a.size();
  double mean = 0;
  for (size_t i = 0; i < n; ++i) mean += a[i] - b[i];
  mean /= static_cast<double>(n);
  double var = 0;
  for (size_t i = 0; i < n; ++i) var += (a[i] - b[i] - mean) * (a[i] - b[i] - mean);
  var /= static_cast<double>(n - 1);
  if (var <= 0) return mean == 0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), mean);
  return mean / std::sqrt(var / static_cast<double>(n));
}

double BootstrapWinProbability(const std::vector<double>& reference, const std::vector<double>& costs, int size,
                               int resamples, uint64_t seed) {
  if (reference.size() != costs.size() || costs.empty() || size < 1 || resamples < 1) {
    throw std::invalid_argument("BootstrapWinProbability: needs two equal-sized samples (" +
                                std::to_string(reference.size()) + " and " + std::to_string(costs.size()) +
                                "), size >= 1 and resamples >= 1");
  }
  std::vector<double> d(costs.size());
  for (size_t i = 0; i < d.size(); ++i) d[i] = reference[i] - costs[i];
  Rng rng(seed);
  int wins = 0;
  for (int r = 0; r < resamples; ++r) {
    double sum = 0;
    for (int k = 0; k < size; ++k) sum += d[rng.Below(d.size())];
    wins += sum > 0;
  }
  return static_cast<double>(wins) / resamples;
}

}  // namespace mrta::sim
