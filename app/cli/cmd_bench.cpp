// mrta bench sim: single-thread simulator speed (median over repeats).
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "cli/commands.h"
#include "cli_options.h"
#include "mrta/infer/isa.h"
#include "mrta/infer/network.h"
#include "mrta/infer/policy.h"
#include "mrta/infer/timing.h"
#include "mrta/train/library.h"
#include "mrta/sim/batch.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"

namespace mrta::cli {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::vector<std::shared_ptr<const sim::Problem>> AuthorsProblems(int count, int tasks, int robots) {
  sim::GeneratorSpec spec;
  spec.generator = "authors";
  spec.tasks = tasks;
  spec.count = count;
  spec.fleet.robots = robots;
  std::vector<std::shared_ptr<const sim::Problem>> out;
  for (sim::Scenario& s : sim::Generate(spec)) {
    out.push_back(std::make_shared<const sim::Problem>(std::move(s), sim::RuleSet::kPaper));
  }
  return out;
}

void BenchSim(int repeats) {
  std::printf("mrta bench sim: single thread, median of %d repeats, authors' 200-task scenarios\n",
              repeats);

  // (1) One whole 200-task / 20-UAV mission under EDF (10 scenarios per repeat).
  const auto problems = AuthorsProblems(10, 200, 20);
  std::unique_ptr<sim::Policy> edf = sim::MakeClassicalPolicy("edf");
  std::vector<double> perMissionMs;
  double decisions = 0;
  for (int rep = 0; rep < repeats; ++rep) {
    const auto t0 = Clock::now();
    for (size_t i = 0; i < problems.size(); ++i) {
      sim::Mission m(problems[i]);
      sim::Rng rng(i);
      decisions += sim::FlyMission(m, *edf, rng).decisions;
    }
    perMissionMs.push_back(1e3 * Seconds(t0, Clock::now()) / problems.size());
  }
  const double edfMs = sim::Median(perMissionMs);
  std::printf("  EDF mission, 200 tasks / 20 UAVs : %8.4f ms per mission (%.0f decisions)   goal <= 1 ms  %s\n",
              edfMs, decisions / (repeats * problems.size()), edfMs <= 1.0 ? "ok" : "MISSED");

  // (2) Batched stepping of 100 missions with random feasible actions.
  sim::MissionBatch batch(AuthorsProblems(100, 200, 20));
  std::vector<int> actions(batch.Size(), 0);
  sim::Rng rng(42);
  std::vector<double> rates;
  for (int rep = 0; rep < repeats; ++rep) {
    batch.Reset();
    long steps = 0;
    const auto t0 = Clock::now();
    while (!batch.AllDone()) {
      for (int b = 0; b < batch.Size(); ++b) {
        const sim::Mission& m = batch[b];
        if (m.Done()) continue;
        const sim::NodeSpan f = m.FeasibleNodes();
        actions[b] = f[rng.Below(f.size())];
        ++steps;
      }
      batch.Step(actions.data());
    }
    rates.push_back(steps / Seconds(t0, Clock::now()));
  }
  const double rate = sim::Median(rates);
  std::printf("  batched stepping, 100 missions   : %8.2f M decisions/s (random feasible)  goal >= 5 M/s  %s\n",
              rate / 1e6, rate >= 5e6 ? "ok" : "MISSED");
}

void BenchInfer(int repeats, const std::string& wasmJs) {
  std::printf("mrta bench infer: single thread, median of %d repeats, 10 of the authors' 200-task scenarios, 20 UAVs,\n"
              "randomly initialised policies (speed does not depend on the weights)\n", repeats);
  // The kernels' instruction-set variant (MRTA_ISA forces one): the native rows' build.
  const infer::Isa isa = infer::ActiveIsa();
  std::printf("native kernels: %s\n", infer::DescribeActiveIsa().c_str());
  const std::string nativeBuild = std::string("native, ") + infer::IsaName(isa);
  std::printf("| model | build | encoder per mission | per decision | greedy mission | decisions |\n");
  std::printf("|-------|-------|--------------------:|-------------:|---------------:|----------:|\n");
  const auto problems = AuthorsProblems(10, 200, 20);
  for (const char* kind : {"cam", "am"}) {
    infer::ModelConfig config;
    infer::ParseModelKind(kind, &config.kind);
    const infer::WeightFile weights = train::LoadTrainingLibrary().RandomWeights(config, 1);
    const infer::Network network(weights);
    const infer::InferTiming t = infer::TimeInference(network, problems, repeats);
    std::printf("| %-5s | %s | %16.1f us | %9.2f us | %11.0f us | %9.1f |\n", kind, nativeBuild.c_str(), t.encodeUs,
                t.decisionUs, t.missionUs, t.decisions);
    std::fflush(stdout);
    if (wasmJs.empty()) continue;
    // The WebAssembly build of the same measurement, under node.
    char path[] = "/tmp/mrta-bench-XXXXXX";
    const int fd = mkstemp(path);
    if (fd < 0) throw std::runtime_error("cannot create a temporary weight file");
    close(fd);
    weights.Write(path);
    // Twice: with V8's optimising compiler up front (--no-liftoff: the steady state a
    // page reaches as V8 tiers up hot functions; wasm has no on-stack replacement, so a
    // single long-running call like this bench would otherwise stay in baseline code),
    // and with node's default tiering.
    for (const char* flags : {"--no-liftoff", ""}) {
      const std::string cmd = std::string("node --no-experimental-fetch ") + flags + " '" + wasmJs + "' '" + path +
                              "' " + std::to_string(repeats);
      std::FILE* pipe = popen(cmd.c_str(), "r");
      char line[512] = {0};
      double enc = 0, dec = 0, mis = 0, n = 0;
      const bool ok = pipe && std::fgets(line, sizeof line, pipe) &&
                      std::sscanf(line, "encode_us=%lf decision_us=%lf mission_us=%lf decisions=%lf", &enc, &dec, &mis,
                                  &n) == 4;
      if (pipe) pclose(pipe);
      const char* build = *flags ? "wasm, optimised" : "wasm, default tiering";
      if (!ok) {
        std::printf("| %-5s | %s | (node run failed: %s) |\n", kind, build, line);
        continue;
      }
      std::printf("| %-5s | %s | %16.1f us | %9.2f us | %11.0f us | %9.1f |   %.2fx native per decision\n", kind,
                  build, enc, dec, mis, n, dec / t.decisionUs);
    }
    std::remove(path);
  }
}

/// CPU time of the calling thread, in seconds: on a shared host, what one core spent.
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// A greedy network mission on one large flood scenario per size: the times from the
/// scenario to the last decision, single thread (docs/benchmarks.md#scale).
void BenchScale(const std::string& weights, const std::vector<int>& sizes, int robots) {
  std::printf("mrta bench scale: single thread, one greedy mission per size, flood scenarios (seed 1), %d UAVs, %s\n",
              robots, weights.c_str());
  std::printf("native kernels: %s\n", infer::DescribeActiveIsa().c_str());
  const auto network = infer::Network::Load(weights);
  std::printf("| tasks | problem | encoder | decisions | per decision | feasible per decision | mission | mission CPU | goal (CPU) |\n");
  std::printf("|------:|--------:|--------:|----------:|-------------:|----------------------:|--------:|------------:|-----:|\n");
  for (int tasks : sizes) {
    sim::GeneratorSpec spec;
    spec.generator = "flood";
    spec.tasks = tasks;
    spec.count = 1;
    spec.seed = 1;
    spec.fleet.robots = robots;
    sim::Scenario scenario = sim::Generate(spec)[0];
    const double cpu0 = ThreadCpuSeconds();
    const auto t0 = Clock::now();
    const auto problem = std::make_shared<const sim::Problem>(std::move(scenario), sim::RuleSet::kPaper);
    const auto t1 = Clock::now();
    infer::Encoding encoding;
    network->Encode(*problem, &encoding);
    const auto t2 = Clock::now();
    sim::Mission mission(problem);
    std::vector<float> logProbs;
    sim::Rng rng(1);
    const infer::DecodeOptions greedy;
    long decisions = 0;
    double feasible = 0;
    while (!mission.Done()) {
      network->LogProbs(mission, &encoding, &logProbs);
      feasible += static_cast<double>(encoding.Actions().size());
      mission.Step(infer::SelectNode(logProbs, encoding.Actions().Nodes(), greedy, rng));
      ++decisions;
    }
    const auto t3 = Clock::now();
    const double cpu = ThreadCpuSeconds() - cpu0;
    std::printf("| %5d | %6.3f s | %6.3f s | %9ld | %9.1f us | %21.0f | %6.2f s | %9.2f s | %s |\n", tasks,
                Seconds(t0, t1), Seconds(t1, t2), decisions, 1e6 * Seconds(t2, t3) / std::max(1L, decisions),
                feasible / std::max(1L, decisions), Seconds(t0, t3), cpu,
                tasks >= 20000 ? (cpu <= 5.0 ? "<= 5 s met" : "<= 5 s NOT met") : "");
    std::fflush(stdout);
  }
}

}  // namespace

void RegisterBench(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks (speed goals; never run as tests)");
  bench->require_subcommand(1);
  auto repeats = std::make_shared<int>(21);
  CLI::App* sim = bench->add_subcommand("sim", "Simulator: EDF mission time and batched stepping rate");
  sim->add_option("--repeats", *repeats, "repeats (the median is reported)")->check(mrta::app::Within(1, 100000))->capture_default_str();
  sim->callback([repeats]() { BenchSim(*repeats); });
  auto inferRepeats = std::make_shared<int>(5);
  auto wasm = std::make_shared<std::string>(MRTA_WASM_BENCH);
  CLI::App* infer = bench->add_subcommand("infer", "CAM and AM inference: encoder, decision and mission time, native and WebAssembly");
  infer->add_option("--repeats", *inferRepeats, "repeats (the median is reported)")->check(mrta::app::Within(1, 1000))->capture_default_str();
  infer->add_option("--wasm", *wasm, "the WebAssembly bench (node script); \"\" to skip")->capture_default_str();
  infer->callback([inferRepeats, wasm]() { BenchInfer(*inferRepeats, *wasm); });
  RegisterBenchStartup(*bench);
  auto scaleWeights = std::make_shared<std::string>("assets/policies/cam-pooled.bin");
  auto scaleSizes = std::make_shared<std::vector<int>>(std::vector<int>{2500, 5000, 10000, 20000});
  auto scaleRobots = std::make_shared<int>(100);
  CLI::App* scale = bench->add_subcommand("scale", "A greedy network mission on flood scenarios of up to 20,000 tasks");
  scale->add_option("--weights", *scaleWeights, "the network's weight file")->capture_default_str();
  scale->add_option("--tasks", *scaleSizes, "scenario sizes (tasks)")->check(mrta::app::Within(2, 1000000))->capture_default_str();
  scale->add_option("--robots", *scaleRobots, "UAVs")->check(mrta::app::Within(1, 10000))->capture_default_str();
  scale->callback([scaleWeights, scaleSizes, scaleRobots]() { BenchScale(*scaleWeights, *scaleSizes, *scaleRobots); });
}

}  // namespace mrta::cli
