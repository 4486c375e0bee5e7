// mrta gen: write a generated dataset.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli_options.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/generators.h"

namespace mrta::cli {

void RegisterGen(CLI::App& app) {
  auto spec = std::make_shared<sim::GeneratorSpec>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("gen", "Generate a scenario dataset (JSON Lines, or JSON for one)");
  cmd->add_option("--generator,-g", spec->generator, "paper | authors | flood")
      ->check(CLI::IsMember({"paper", "authors", "flood"}))
      ->capture_default_str();
  // The ranges are the scenario format's, checked with every other field of the spec by
  // sim::CheckGeneratorSpec (which sim::Generate applies too: the studio, recipes).
  cmd->add_option("--tasks,-n", spec->tasks, "tasks per scenario (1.." + std::to_string(sim::kMaxTasks) + ")")->capture_default_str();
  cmd->add_option("--robots,-r", spec->fleet.robots, "UAVs (1.." + std::to_string(sim::kMaxRobots) + ")")->capture_default_str();
  cmd->add_option("--count,-c", spec->count, "scenarios (tasks x count at most 5e7)")->capture_default_str();
  cmd->add_option("--seed,-s", spec->seed, "seed (authors: numpy's legacy seed, 1234 = the test sets)")->capture_default_str();
  cmd->add_option("--range", spec->fleet.rangeKm, "ferry range per tour, km")->capture_default_str();
  cmd->add_option("--capacity", spec->fleet.capacity, "kits per tour")->capture_default_str();
  cmd->add_option("--speed", spec->fleet.speedKmh, "speed, km/h")->capture_default_str();
  cmd->add_option("--width", spec->widthKm, "area width, km (at most 1e6)")->capture_default_str();
  cmd->add_option("--height", spec->heightKm, "area height, km (at most 1e6)")->capture_default_str();
  cmd->add_option("--known", spec->dynamic.knownShare,
                  "dynamic missions (paper, flood): share of the victims known at t = 0; the others are reported "
                  "during the mission (flood: as the water reaches them)")
      ->capture_default_str();
  cmd->add_option("--losses", spec->dynamic.lossesPerMission,
                  "dynamic missions: expected UAVs lost per mission (each at a uniform time in [0, 1) h)")
      ->capture_default_str();
  cmd->add_option("-o,--out", *out, "output file (.jsonl for a dataset, .json for one scenario; - for standard output)")
      ->required()
      ->check(mrta::app::NonEmptyPath());
  cmd->callback([spec, out]() {
    // Every option before anything is generated: "--width: must be a finite number, got nan".
    const std::string problem = sim::CheckGeneratorSpec(*spec);
    if (!problem.empty()) throw std::invalid_argument("--" + problem);
    const std::vector<sim::Scenario> scenarios = sim::Generate(*spec);
    io::SaveScenarios(*out, scenarios);
    std::fprintf(stderr, "mrta gen: wrote %zu %s scenarios (%d tasks, %d UAVs) to %s\n",
                 scenarios.size(), spec->generator.c_str(), spec->tasks, spec->fleet.robots,
                 out->c_str());
  });
}

}  // namespace mrta::cli
