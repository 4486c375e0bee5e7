// mrta-studio: the desktop app. Parses the command line, opens the platform's window and
// runs the studio in a plain loop: read input, build the frame, render, capture, swap.
#include <imgui.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>

#include "capture.h"
#include "cli_options.h"
#include "live/job.h"
#include "mrta/infer/blas.h"
#include "platform/platform.h"
#include "studio.h"

namespace {

/// Time the main loop gives job runners without threads each frame.
constexpr double kJobSliceBudgetMs = 8;

}  // namespace

int main(int argc, char** argv) {
  namespace studio = mrta::studio;
  mrta::infer::SingleThreadedBlas();  // as the trainer and mrta: the same products everywhere
  CLI::App app{"MRTA Studio: watch, edit and compare multi-robot task allocation missions, and train policies"};
  studio::StudioOptions options;
  studio::CaptureOptions capture;
  std::string size = "1600x900";
  double speed = 0;
  const CLI::Validator file = mrta::app::NonEmptyPath();
  app.add_option("--scenario", options.scenario, "scenario file to open (.json, or .jsonl with --index)")->check(file);
  app.add_option("--index", options.index, "scenario of a .jsonl dataset (0-based)")->check(mrta::app::AtLeast(0));
  app.add_option("--generate", options.generate, "generate instead: GENERATOR:TASKS:UAVS:SEED (e.g. flood:1000:50:1)");
  app.add_option("--open", options.open, "open a share link (quote it: it holds a '#'), e.g. 'index.html#v1.AQ...'")
      ->excludes(app.get_option("--scenario"))
      ->excludes(app.get_option("--generate"));
  app.add_option("--share-base", options.shareBase, "the page Copy share link links to (its address without '#')")
      ->capture_default_str();
  app.add_option("--policy", options.policy, "policy spec: cam:FILE, am:FILE[,best=K], edf, slack, ...")
      ->check(CLI::Validator(studio::PolicySpecProblem, "SPEC"));
  app.add_option("--time", options.timeH, "start paused at this mission time (hours)")->check(mrta::app::AtLeast(0));
  app.add_option("--speed", speed, "start playing at this speed (1 = a mission minute per second)");
  app.add_option("--screenshot", capture.screenshot, "render one frame to this PNG and exit (also writes PNG.json)")
      ->check(file);
  app.add_option("--size", size, "window size WxH");
  app.add_option("--panel", options.panel, "panel in front: mission, editor, compare, training");
  app.add_option("--capture-delay", capture.captureDelayS, "--screenshot: wait this many seconds first (live charts)");
  app.add_option("--settings", options.settingsDir, "settings directory (default ~/.config/mrta-studio)");
  app.add_option("--assets", options.assetsDir, "assets directory (policies/)");
  app.add_option("--resume-run", options.resumeRun, "resume this training run directory at start");
  app.add_option("--follow-run", options.followRun,
                 "follow this training run directory, trained by another process (mrta train), at start");
  app.add_flag("--edit", options.edit, "start with the add-task tool");
  app.add_flag("--compare", options.compare, "run the policy comparison at start");
  app.add_flag("--improve", options.improve, "start Improve plan once the mission is planned");
  app.add_option("--measure-frames", capture.measureFrames, "measure the CPU time of this many frames, print it and exit");
  app.add_flag("--measure-train", capture.measureTrain, "--measure-frames: with a training run going on (a temporary directory)");
  app.add_option("--measure-out", capture.measureOut, "--measure-frames: also write the figures as JSON here")->check(file);
  mrta::app::StrictNumbers(app);  // after every option: integers and reals read strictly
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "mrta-studio: error: %s (see --help)\n", e.what());  // one line, as mrta's
    return 2;
  }
  options.ignoreMouse = !capture.screenshot.empty();
  studio::WindowOptions window;
  if (std::sscanf(size.c_str(), "%dx%d", &window.width, &window.height) != 2 || window.width < 320 ||
      window.height < 240 || window.width > 8192 || window.height > 8192) {
    std::fprintf(stderr, "mrta-studio: error: --size: expected WxH between 320x240 and 8192x8192, got '%s'\n", size.c_str());
    return 1;
  }
  if (!options.scenario.empty() && !std::filesystem::exists(options.scenario)) {
    std::fprintf(stderr, "mrta-studio: error: --scenario: %s: no such file\n", options.scenario.c_str());
    return 1;
  }

  window.sync = capture.Offline() ? studio::WindowOptions::Sync::kUnthrottled : studio::WindowOptions::Sync::kVsync;
  std::string error;
  const std::unique_ptr<studio::Platform> platform = studio::Platform::Open(window, &error);
  if (!platform) {
    std::fprintf(stderr, "mrta-studio: error: %s\n", error.c_str());
    return 2;
  }
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  int exitCode = 0;
  {
    studio::Capture capturing(capture);  // outlives the studio: removes its training directory last
    studio::Studio app(options);
    platform->LoadFont(app.model().settings.fontSize);
    platform->InitImGui();
    if (speed > 0) app.Play(speed);
    if (const std::string problem = capturing.Start(app); !problem.empty()) {
      std::fprintf(stderr, "mrta-studio: error: %s\n", problem.c_str());
      return 1;
    }
    while (!platform->ShouldClose() && !app.quitRequested()) {
      platform->PollEvents();
      capturing.BeginFrame();
      platform->NewFrame();
      app.BuildFrame();
      platform->Render(ImGui::GetDrawData());
      if (capturing.EndFrame(*platform, app, &exitCode) == studio::AfterFrame::kStop) break;
      studio::RunJobSlices(kJobSliceBudgetMs);
      platform->SwapBuffers();
    }
    capturing.Finish(app);
    platform->Hide();  // the teardown below may wait for a training step
    platform->ShutdownImGui();
    // The studio's destructor stops the trainer and saves the settings.
  }
  ImGui::DestroyContext();
  return exitCode;
}
