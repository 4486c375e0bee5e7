#include "mrta/eval/statistics.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "mrta/sim/rng.h"

namespace mrta::eval {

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
  sim::Rng rng(seed);
  int wins = 0;
  for (int r = 0; r < resamples; ++r) {
    double sum = 0;
    for (int k = 0; k < size; ++k) sum += d[rng.Below(d.size())];
    wins += sum > 0;
  }
  return static_cast<double>(wins) / resamples;
}

}  // namespace mrta::eval
