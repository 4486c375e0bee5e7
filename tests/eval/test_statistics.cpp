// Paired statistics and the thread pool (mrta/eval).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>
#include <vector>

#include "mrta/eval/parallel.h"
#include "mrta/eval/statistics.h"

namespace mrta::eval {
namespace {

// The paired t statistic by hand: differences 1, 2, 3, 6 have mean 3, sample variance 14/3,
// so t = 3 / sqrt(14/3 / 4) = 2.7775...; the sign follows a - b; constant differences.
TEST(Statistics, PairedTByHand) {
  const std::vector<double> a = {2, 4, 3, 10}, b = {1, 2, 0, 4};
  EXPECT_NEAR(PairedT(a, b), 3.0 / std::sqrt(14.0 / 3.0 / 4.0), 1e-12);
  EXPECT_NEAR(PairedT(b, a), -3.0 / std::sqrt(14.0 / 3.0 / 4.0), 1e-12);
  EXPECT_EQ(PairedT({1, 2}, {0, 1}), std::numeric_limits<double>::infinity());
  EXPECT_EQ(PairedT({0, 1}, {1, 2}), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(PairedT(a, a), 0.0);
  EXPECT_THROW(PairedT({1}, {2}), std::invalid_argument);
  EXPECT_THROW(PairedT(a, {1, 2}), std::invalid_argument);
}

// The bootstrap win probability in closed form: with 99 missions a little better than the
// reference and one far worse, a draw of n missions wins unless it holds the bad one, so
// P = 0.99^n (0.99 for n = 1, 0.366 for n = 100); certain wins and losses; the seed.
TEST(Statistics, BootstrapWinProbabilityInClosedForm) {
  std::vector<double> reference(100, 0.0), costs(100, -0.01);
  costs[37] = 2.0;
  EXPECT_NEAR(BootstrapWinProbability(reference, costs, 1, 20000, 1), 0.99, 0.003);
  EXPECT_NEAR(BootstrapWinProbability(reference, costs, 100, 20000, 1), std::pow(0.99, 100), 0.01);
  EXPECT_EQ(BootstrapWinProbability(reference, costs, 100, 500, 7), BootstrapWinProbability(reference, costs, 100, 500, 7));
  EXPECT_EQ(BootstrapWinProbability(reference, std::vector<double>(100, -1.0), 50, 100, 1), 1.0);
  EXPECT_EQ(BootstrapWinProbability(reference, std::vector<double>(100, 1.0), 50, 100, 1), 0.0);
  EXPECT_EQ(BootstrapWinProbability(reference, reference, 50, 100, 1), 0.0);  // a tie is not a win
  EXPECT_THROW(BootstrapWinProbability(reference, {1.0}, 10, 10, 1), std::invalid_argument);
  EXPECT_THROW(BootstrapWinProbability(reference, costs, 0, 10, 1), std::invalid_argument);
}

// Every index is handed out once, whatever the thread count; the first failure is
// rethrown after every worker stopped; one worker runs on the calling thread.
TEST(Parallel, HandsOutEveryIndexOnceAndRethrows) {
  for (int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> seen(100);
    ParallelWorkers(100, threads, [&](int, const NextIndex& next) {
      for (int i = next(); i >= 0; i = next()) ++seen[i];
    });
    for (auto& s : seen) EXPECT_EQ(s.load(), 1) << threads;
  }
  std::atomic<int> after{0};
  EXPECT_THROW(ParallelWorkers(1000, 2,
                               [&](int, const NextIndex& next) {
                                 for (int i = next(); i >= 0; i = next()) {
                                   if (i == 10) throw std::runtime_error("ten");
                                   // Work that takes time, as a mission's does: a worker
                                   // free of it would race through every index while
                                   // the other one unwinds its exception.
                                   if (i > 10) std::this_thread::sleep_for(std::chrono::microseconds(200));
                                   if (i > 600) ++after;
                                 }
                               }),
               std::runtime_error);
  EXPECT_LT(after.load(), 390);  // the others stopped early
  EXPECT_EQ(ResolveThreads(3), 3);
  EXPECT_GE(ResolveThreads(0), 1);
}

}  // namespace
}  // namespace mrta::eval
