// Comparing two policies on the same missions: paired statistics.
#pragma once

#include <cstdint>
#include <vector>

namespace mrta::eval {

/// Student's paired t statistic of the mean of a[i] - b[i] (equal sizes, at least 2): the
/// mean difference over its standard error. A constant difference gives +-infinity, none
/// 0. Throws std::invalid_argument for other sizes.
double PairedT(const std::vector<double>& a, const std::vector<double>& b);

/// The bootstrap estimate of the probability that, on `size` missions drawn from the same
/// distribution, the mean of `costs` is lower than that of `reference` (paired: mission i
/// has both costs): the share of `resamples` draws of `size` pairs, with replacement, whose
/// summed difference reference - costs is positive. Unlike the t statistic it keeps the
/// shape of the differences: rare missed tasks (a jump of about 1 in J) and many small
/// distance gains. Deterministic for a seed. Equal sizes of at least 1, size >= 1.
double BootstrapWinProbability(const std::vector<double>& reference, const std::vector<double>& costs, int size,
                               int resamples, uint64_t seed);
/// The draws `mrta eval --against` and the trainer's selection_rule=win use.
constexpr int kWinResamples = 10000;

}  // namespace mrta::eval
