// mrta gen: write a generated dataset.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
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
  cmd->add_option("--tasks,-n", spec->tasks, "tasks per scenario")->check(CLI::Range(1, sim::kMaxTasks))->capture_default_str();
  cmd->add_option("--robots,-r", spec->fleet.robots, "UAVs")->check(CLI::Range(1, sim::kMaxRobots))->capture_default_str();
  cmd->add_option("--count,-c", spec->count, "scenarios")->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd->add_option("--seed,-s", spec->seed, "seed (authors: numpy's legacy seed, 1234 = the test sets)")->capture_default_str();
  cmd->add_option("--range", spec->fleet.rangeKm, "ferry range per tour, km")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--capacity", spec->fleet.capacity, "kits per tour")->check(CLI::Range(1, 1000000))->capture_default_str();
  cmd->add_option("--speed", spec->fleet.speedKmh, "speed, km/h")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--width", spec->widthKm, "area width, km")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--height", spec->heightKm, "area height, km")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--known", spec->dynamic.knownShare,
                  "dynamic missions (paper, flood): share of the victims known at t = 0; the others are reported "
                  "during the mission (flood: as the water reaches them)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--losses", spec->dynamic.lossesPerMission,
                  "dynamic missions: expected UAVs lost per mission (each at a uniform time in [0, 1) h)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("-o,--out", *out, "output file (.jsonl for a dataset, .json for one scenario)")->required();
  cmd->callback([spec, out]() {
    constexpr double kMaxTotalTasks = 5e7;  // about 1.2 GB of scenarios in memory
    if (static_cast<double>(spec->tasks) * spec->count > kMaxTotalTasks) {
      throw std::invalid_argument("--tasks x --count is at most 5e7 per file; write several files");
    }
    if (spec->generator == "authors" && spec->seed > 0xFFFFFFFFull) {
      throw std::invalid_argument("--seed for the authors generator is numpy's 32-bit seed (< 2^32)");
    }
    const std::vector<sim::Scenario> scenarios = sim::Generate(*spec);
    io::SaveScenarios(*out, scenarios);
    std::fprintf(stderr, "mrta gen: wrote %zu %s scenarios (%d tasks, %d UAVs) to %s\n",
                 scenarios.size(), spec->generator.c_str(), spec->tasks, spec->fleet.robots,
                 out->c_str());
  });
}

}  // namespace mrta::cli
