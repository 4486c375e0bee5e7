// mrta init (a randomly initialised policy, LibTorch), mrta info (what a weight file holds)
// and mrta mix (weight-space interpolation of two policies).
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli_options.h"
#include "mrta/infer/weights.h"
#include "mrta/train/library.h"

namespace mrta::cli {

namespace {

struct InitOptions {
  std::string model = "cam";
  std::string context = "paper";
  infer::ModelConfig config;
  uint64_t seed = 1;
  std::string out;
};

}  // namespace

void RegisterModel(CLI::App& app) {
  auto opt = std::make_shared<InitOptions>();
  CLI::App* init = app.add_subcommand("init", "Write a randomly initialised CAM or AM policy");
  init->add_option("--model", opt->model, "cam | am")->check(CLI::IsMember({"cam", "am"}))->capture_default_str();
  init->add_option("--context", opt->context, "paper (fixed fleet size) | pooled (any fleet size)")
      ->check(CLI::IsMember({"paper", "pooled"}))
      ->capture_default_str();
  init->add_option("--robots,-r", opt->config.robots, "fleet size of a paper context")->check(mrta::app::Within(1, 10000))->capture_default_str();
  init->add_option("--embed", opt->config.embed, "embedding size")->capture_default_str();
  init->add_option("--heads", opt->config.heads, "attention heads")->capture_default_str();
  init->add_option("--neighbours,-k", opt->config.neighbours, "CAM: nearest other tasks")->capture_default_str();
  init->add_option("--layers", opt->config.layers, "AM: encoder layers")->capture_default_str();
  init->add_option("--feed-forward", opt->config.feedForward, "AM: feed-forward size")->capture_default_str();
  init->add_option("--seed,-s", opt->seed, "LibTorch seed")->capture_default_str();
  init->add_option("-o,--out", opt->out, "weight file to write")->required()->check(mrta::app::NonEmptyPath());
  init->callback([opt]() {
    infer::ModelConfig c = opt->config;
    infer::ParseModelKind(opt->model, &c.kind);
    infer::ParseContextKind(opt->context, &c.context);
    if (c.context == infer::ContextKind::kPooled) c.robots = 0;
    const std::string problem = c.Check();
    if (!problem.empty()) throw std::invalid_argument(problem);
    train::LoadTrainingLibrary().RandomWeights(c, opt->seed).Write(opt->out);
    std::fprintf(stderr, "mrta init: wrote a %s/%s policy to %s\n", opt->model.c_str(), opt->context.c_str(),
                 opt->out.c_str());
  });

  auto file = std::make_shared<std::string>();
  auto tensors = std::make_shared<bool>(false);
  CLI::App* info = app.add_subcommand("info", "Print a weight file's architecture and parameter counts");
  info->add_option("file", *file, "weight file")->required()->check(CLI::ExistingFile);
  info->add_flag("--tensors", *tensors, "also list every tensor");
  info->callback([file, tensors]() {
    const infer::WeightFile w = infer::WeightFile::Read(*file);
    std::printf("%s: MRTA weight file, format version %u\n", file->c_str(), infer::kWeightFormatVersion);
    std::printf("%s", w.config.ToText().c_str());
    std::printf("context_size=%d\n", w.config.ContextSize());
    std::printf("| block   | parameters |\n|---------|-----------:|\n");
    for (const auto& [block, count] : w.ParameterCounts()) {
      std::printf("| %-7s | %10lld |\n", block.c_str(), static_cast<long long>(count));
    }
    if (*tensors) {
      for (const infer::TensorSpec& s : infer::ArchitectureTensors(w.config)) {
        std::string shape;
        for (int64_t d : s.shape) shape += (shape.empty() ? "" : " x ") + std::to_string(d);
        std::printf("  %-32s %-9s %s\n", s.name.c_str(), s.block.c_str(), shape.c_str());
      }
    }
  });

  struct MixOptions {
    std::string a, b, out;
    double t = 0.5;
  };
  auto mix = std::make_shared<MixOptions>();
  CLI::App* m = app.add_subcommand(
      "mix", "Interpolate two policies' weights: (1 - t) A + t B (a fine-tuned file and its origin)");
  m->add_option("a", mix->a, "weight file A (t = 0)")->required()->check(CLI::ExistingFile);
  m->add_option("b", mix->b, "weight file B (t = 1), same architecture; the dynamic features and fleet code may differ")
      ->required()
      ->check(CLI::ExistingFile);
  m->add_option("-t,--weight", mix->t, "share of B")->check(mrta::app::Within(0.0, 1.0))->capture_default_str();
  m->add_option("-o,--out", mix->out, "weight file to write")->required()->check(mrta::app::NonEmptyPath());
  m->callback([mix]() {
    const std::string overwrite = mrta::app::OutputOverInput({{"-o", mix->out}}, {{"A", mix->a}, {"B", mix->b}});
    if (!overwrite.empty()) throw std::invalid_argument(overwrite);
    const infer::WeightFile a = infer::WeightFile::Read(mix->a), b = infer::WeightFile::Read(mix->b);
    infer::WeightFile out;
    try {
      out = infer::Interpolate(a, b, mix->t);
    } catch (const infer::WeightError& e) {
      throw infer::WeightError(mix->a + " + " + mix->b + ": " + e.what());
    }
    out.Write(mix->out);
    std::fprintf(stderr, "mrta mix: wrote %.3g x %s + %.3g x %s (dynamic=%s, fleet=%s) to %s\n", 1.0 - mix->t,
                 mix->a.c_str(), mix->t, mix->b.c_str(), infer::DynamicKindName(out.config.dynamic),
                 infer::FleetCodeName(out.config.fleet), mix->out.c_str());
  });
}

}  // namespace mrta::cli
