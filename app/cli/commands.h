// The `mrta` subcommands. Each Register* adds one subcommand to the app; the callback
// throws std::exception on error, which main() turns into a one-line message and exit 1.
#pragma once

#include <CLI/CLI.hpp>

namespace mrta::cli {

void RegisterGen(CLI::App& app);
void RegisterEval(CLI::App& app);
void RegisterReplay(CLI::App& app);
void RegisterBench(CLI::App& app);
/// Adds `bench startup` to the bench subcommand (bench_startup.cpp).
void RegisterBenchStartup(CLI::App& bench);
void RegisterModel(CLI::App& app);
/// After RegisterBench: adds `bench train` to it.
void RegisterTrain(CLI::App& app);
/// `mrta report`: the results report (Markdown and gnuplot figures) from the shipped policies.
void RegisterReport(CLI::App& app);
/// `mrta share`: a share link for a scenario and a policy, or a link read back.
void RegisterShare(CLI::App& app);
/// `mrta export-web`: a static web demo folder opening on a mission.
void RegisterExportWeb(CLI::App& app);

/// Exit code a subcommand asks for (e.g. replay found rule violations); 0 by default.
int& ExitCode();

}  // namespace mrta::cli
