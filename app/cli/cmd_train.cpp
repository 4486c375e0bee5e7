// mrta train: REINFORCE with a greedy-rollout baseline; mrta bench train.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "cli/commands.h"
#include "cli/launch.h"
#include "cli_options.h"
#include "cli/progress.h"
#include "mrta/sim/files.h"
#include "mrta/train/library.h"
#include "mrta/train/recipe.h"

namespace mrta::cli {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnInterrupt(int) { g_stop = true; }

struct TrainOptions {
  std::string config, out, resume, recipe;
  std::vector<std::string> set;
  int nproc = 0;  ///< > 0: run as that many local ranks (launch.h)
};

train::TrainConfig ReadConfig(const std::string& file, const std::vector<std::string>& overrides) {
  train::TrainConfig c;
  std::string text = file.empty() ? "" : sim::ReadWholeFile(file, {sim::kMaxTextFileBytes, sim::Pipes::kRead, "training configuration"});
  for (const std::string& o : overrides) text += "\n" + o;
  const std::string problem = c.Apply(text);
  if (!problem.empty()) throw std::invalid_argument((file.empty() ? std::string("--set") : file) + ": " + problem);
  return c;
}

/// mrta train --recipe FILE --out DIR, or --resume DIR of a recipe run.
void RunRecipe(const TrainOptions& opt) {
  if (!opt.recipe.empty() && !opt.config.empty()) throw std::invalid_argument("--recipe and --config exclude each other");
  if (!opt.recipe.empty() && !opt.resume.empty()) throw std::invalid_argument("--recipe starts a run: give --out DIR, not --resume");
  if (!opt.recipe.empty() && opt.out.empty()) throw std::invalid_argument("--recipe needs --out DIR");
  std::string overrides;
  for (const std::string& o : opt.set) overrides += o + "\n";
  const train::TrainingLibrary& library = train::LoadTrainingLibrary();
  std::unique_ptr<train::RecipeRun> run = opt.recipe.empty()
                                              ? train::RecipeRun::Resume(opt.resume, library, overrides)
                                              : train::RecipeRun::Start(opt.recipe, opt.out, library, overrides);
  const std::string dir = opt.recipe.empty() ? opt.resume : opt.out;
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
  std::unique_ptr<ProgressBar> bar;
  int done = 0, batches = 0;
  run->Run(
      &g_stop,
      [&](size_t i, const std::string& name) {
        const train::TrainConfig c = run->recipe().StageConfig(i, dir);
        batches = c.instancesPerEpoch / c.batch;
        if (train::IsOtherRank()) return;
        std::fprintf(stderr, "mrta train: recipe stage %zu of %zu: %s\n", i + 1, run->recipe().stages.size(), name.c_str());
        bar.reset();
        done = 0;
      },
      [&](const train::RecipeMetric& m) {
        const bool step = m.metric.IsStep();
        if (train::IsOtherRank()) return;  // rank 0 reports
        if (!bar) bar = std::make_unique<ProgressBar>(m.stage + " epoch", batches);
        if (step) {
          bar->Update(++done);
          return;
        }
        bar->Finish();
        bar.reset();
        std::printf("{\"stage\":\"%s\",%s\n", m.stage.c_str(), m.metric.json.c_str() + 1);
        std::fflush(stdout);
        done = 0;
      });
  if (bar) bar->Finish();
  if (train::IsOtherRank()) return;
  if (g_stop) {
    std::fprintf(stderr, "mrta train: interrupted; saved the current stage's checkpoint (continue with --resume %s)\n",
                 dir.c_str());
  } else {
    std::fprintf(stderr, "mrta train: recipe done; policy %s/policy.bin, summary %s/recipe.json\n", dir.c_str(), dir.c_str());
  }
}

}  // namespace

void RegisterTrain(CLI::App& app) {
  auto opt = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "Train a CAM or AM policy (REINFORCE, greedy-rollout baseline)");
  cmd->add_option("--config,-c", opt->config, "config file (key=value lines; see docs/training.md)")
      ->check(mrta::app::NonEmptyPath());
  cmd->add_option("--set", opt->set,
                  "override a config key: --set epochs=5 (repeatable; with --resume only learning_rate, epochs, threads, "
                  "selection, selection_reference and the imitate_* keys)");
  cmd->add_option("--out,-o", opt->out, "run directory for a new run")->check(mrta::app::NonEmptyPath());
  cmd->add_option("--resume", opt->resume, "continue the run (or recipe run) in this directory")
      ->check(mrta::app::NonEmptyPath());
  cmd->add_option("--recipe", opt->recipe,
                  "run every stage of a recipe (assets/policies/recipes/*.recipe) in --out DIR; --set keys apply to "
                  "every stage")
      ->check(mrta::app::NonEmptyPath());
  cmd->add_option("--nproc", opt->nproc,
                  "run as N data-parallel ranks on this machine (loopback; see docs/training.md#many-machines)")
      ->check(mrta::app::Within(1, 256));
  cmd->callback([opt]() {
    // The run directory's files are never the configuration or recipe read.
    const std::string dir = !opt->resume.empty() ? opt->resume : opt->out;
    std::vector<mrta::app::NamedPath> outputs;
    for (const char* file : {"config.txt", "checkpoint.bin", "metrics.jsonl", "policy-best.bin", "policy-last.bin",
                             "recipe.txt", "recipe.json", "policy.bin", "lock"}) {
      outputs.push_back({"the run's", dir + "/" + file});
    }
    const std::string overwrite = mrta::app::OutputOverInput(outputs, {{"--config", opt->config}, {"--recipe", opt->recipe}});
    if (!overwrite.empty()) throw std::invalid_argument(overwrite);
    // c10d logs its socket retries through glog to stderr; its errors reach us as
    // exceptions and become one line. Read when LibTorch loads, so set before that.
    setenv("GLOG_minloglevel", "3", 0);
    if (opt->nproc > 0 && !LaunchedRank()) {
      ExitCode() = LaunchLocalRanks(opt->nproc);
      return;
    }
    if (!opt->recipe.empty() || (!opt->resume.empty() && train::RecipeRun::IsRecipeRun(opt->resume))) {
      RunRecipe(*opt);
      return;
    }
    std::unique_ptr<train::TrainingRun> trainer;
    if (!opt->resume.empty()) {
      std::string overrides;
      for (const std::string& o : opt->set) overrides += o + "\n";
      trainer = train::LoadTrainingLibrary().ResumeRun(opt->resume, overrides);
    } else if (!opt->out.empty()) {
      trainer = train::LoadTrainingLibrary().NewRun(ReadConfig(opt->config, opt->set), opt->out);
    } else {
      throw std::invalid_argument("give --out DIR for a new run or --resume DIR");
    }
    const train::TrainConfig& c = trainer->config();
    std::signal(SIGINT, OnInterrupt);
    std::signal(SIGTERM, OnInterrupt);
    const int batches = c.instancesPerEpoch / c.batch;
    if (train::IsOtherRank()) {  // data-parallel: rank 0 reports
      trainer->Run(&g_stop);
      return;
    }
    auto bar = std::make_unique<ProgressBar>("epoch " + std::to_string(trainer->Epoch()), batches);
    int done = 0;
    trainer->Run(&g_stop, [&](const train::Metric& m) {
      if (m.IsStep()) {
        bar->Update(++done);
        return;
      }
      bar->Finish();
      std::printf("%s\n", m.json.c_str());
      std::fflush(stdout);
      done = 0;
      bar = std::make_unique<ProgressBar>("epoch " + std::to_string(trainer->Epoch() + 1), batches);
    });
    bar->Finish();
    if (g_stop || trainer->Epoch() < c.epochs) {  // a stop, here or (data-parallel) on another rank
      std::fprintf(stderr, "mrta train: interrupted; saved %s/checkpoint.bin (continue with --resume %s)\n", dir.c_str(),
                   dir.c_str());
    } else {
      std::fprintf(stderr, "mrta train: %d epochs done; best policy %s/policy-best.bin\n", trainer->Epoch(), dir.c_str());
    }
  });

  auto bench = std::make_shared<TrainOptions>();
  CLI::App* b = nullptr;
  for (CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_name() == "bench") b = sub;
  }
  if (!b) return;
  CLI::App* t = b->add_subcommand("train", "One training epoch at the paper's settings, timed by part");
  t->add_option("--config,-c", bench->config, "config file (default: the paper's CAM settings)");
  t->add_option("--set", bench->set, "override a config key (repeatable), e.g. --set model.model=am");
  t->callback([bench]() {
    const train::TrainConfig config = ReadConfig(bench->config, bench->set);
    std::printf("mrta bench train: %s", train::LoadTrainingLibrary().BenchEpoch(config).c_str());
  });

  auto pass = std::make_shared<TrainOptions>();
  auto decisions = std::make_shared<int>(200);  // a batch of 200-task missions with 20 UAVs pads to about 200
  auto repeats = std::make_shared<int>(10);
  CLI::App* p = b->add_subcommand("pass", "One training step's LibTorch pass alone (encoder, decoder, backward), repeated");
  p->add_option("--config,-c", pass->config, "config file (default: the paper's CAM settings)");
  p->add_option("--set", pass->set, "override a config key (repeatable), e.g. --set model.model=am");
  p->add_option("--decisions", *decisions, "recorded decisions per mission")->check(mrta::app::Within(1, 10000))->capture_default_str();
  p->add_option("--repeats", *repeats, "timed repeats (the median is reported)")->check(mrta::app::Within(1, 1000))->capture_default_str();
  p->callback([pass, decisions, repeats]() {
    const train::TrainConfig config = ReadConfig(pass->config, pass->set);
    std::printf("mrta bench pass: %s", train::LoadTrainingLibrary().BenchPass(config, *decisions, *repeats).c_str());
  });
}

}  // namespace mrta::cli
