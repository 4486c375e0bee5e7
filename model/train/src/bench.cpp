// The trainer's benchmarks: one epoch by part, and one step's LibTorch pass (trainer.h).
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "mrta/infer/blas.h"
#include "mrta/infer/features.h"
#include "mrta/sim/evaluate.h"
#include "mrta/train/trainer.h"
#include "nets.h"

namespace mrta::train {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
double Seconds(Clock::time_point from, Clock::time_point to) { return std::chrono::duration<double>(to - from).count(); }
}  // namespace

std::string BenchEpoch(const TrainConfig& config) {
  const std::string dir = (fs::temp_directory_path() / ("mrta-bench-train-" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  TrainConfig c = config;
  c.epochs = 1;
  const auto t0 = Clock::now();
  std::string report;
  {
    Trainer trainer(c, dir);
    EpochMetrics last;
    trainer.Run(nullptr, [&](const Metric& m) {
      if (m.IsEpoch()) last = m.epoch;
    });
    const double total = std::chrono::duration<double>(Clock::now() - t0).count();
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "one epoch: %d instances, batch %d, %d-%d tasks, %d-%d UAVs, %s/%s, %d threads\n"
                  "| part | seconds |\n|---|---:|\n| sampling rollouts | %.1f |\n| baseline rollouts | %.1f |\n"
                  "| forward/backward | %.1f |\n| optimiser | %.1f |\n| baseline test (%d greedy) | %.1f |\n"
                  "| epoch total (incl. validation of %d) | %.1f |\n| peak memory | %.2f GiB |\n",
                  c.instancesPerEpoch, c.batch, c.tasksMin, c.tasksMax, c.robotsMin, c.robotsMax,
                  infer::ModelKindName(c.model.kind), infer::ContextKindName(c.model.context),
                  ThreadsOf(c),
                  last.timeSamplingS, last.timeBaselineS, last.timeForwardBackwardS,
                  last.timeOptimizerS, c.baselineInstances, last.timeBaselineTestS,
                  c.validationInstances, total, usage.ru_maxrss / (1024.0 * 1024.0));
    report = buf;
  }
  fs::remove_all(dir);
  return report;
}

std::string BenchPass(const TrainConfig& config, int decisions, int repeats) {
  if (config.model.context != infer::ContextKind::kPaper || config.model.dynamic != infer::DynamicKind::kNone) {
    throw std::invalid_argument("bench pass: the paper context without dynamic features only");
  }
  if (decisions < 1 || repeats < 1) throw std::invalid_argument("bench pass: decisions and repeats must be >= 1");
  const std::string problem = config.Check();
  if (!problem.empty()) throw std::invalid_argument("bench pass: " + problem);
  torch::set_num_threads(ThreadsOf(config));
  infer::SingleThreadedBlas();
  torch::manual_seed(config.seed);
  PolicyNet net(config.model);
  KoolInit(*net);
  net->train();
  const int64_t b = config.batch, n = config.tasksMax + 1, t = decisions, robots = config.robotsMax;
  const int64_t k = infer::EffectiveNeighbours(config.model.neighbours, static_cast<int>(n - 1));
  const torch::Tensor nodes = torch::rand({b, n, 3});
  const torch::Tensor neighbours = k > 0 ? torch::randint(0, n, {b, n - 1, k}, torch::kLong) : torch::Tensor();
  DecisionBatch d;
  d.current = torch::randint(0, n, {b, t}, torch::kLong);
  d.own = torch::rand({b, t, infer::kOwnFeatures});
  d.robots = torch::rand({b, t, 4 * robots});
  d.feasible = torch::rand({b, t, n}) < 0.5;
  d.feasible.index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 0}, true);  // the depot
  const torch::Tensor actions = torch::zeros({b, t, 1}, torch::kLong);
  std::vector<double> encode, decode, backward, total;
  for (int r = 0; r < repeats + 2; ++r) {
    net->zero_grad();
    const auto t0 = Clock::now();
    const torch::Tensor h = net->Encode(nodes, neighbours);
    const auto t1 = Clock::now();
    const torch::Tensor loss = net->LogProbs(net->Precompute(h, nodes), d).gather(2, actions).sum();
    const auto t2 = Clock::now();
    loss.backward();
    const auto t3 = Clock::now();
    if (r < 2) continue;  // warm-up
    encode.push_back(Seconds(t0, t1));
    decode.push_back(Seconds(t1, t2));
    backward.push_back(Seconds(t2, t3));
    total.push_back(Seconds(t0, t3));
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s/paper, %lld missions of %d tasks, %d UAVs, %d decisions each, %d threads, median of %d\n"
                "| part | seconds |\n|---|---:|\n| encoder forward | %.3f |\n| decoder forward | %.3f |\n"
                "| backward | %.3f |\n| pass | %.3f |\n",
                infer::ModelKindName(config.model.kind), static_cast<long long>(b), config.tasksMax, config.robotsMax,
                decisions, torch::get_num_threads(), repeats, sim::Median(encode), sim::Median(decode),
                sim::Median(backward), sim::Median(total));
  return buf;
}

}  // namespace mrta::train
