// The studio's offline modes: --screenshot (one frame to a PNG once the mission is
// planned, with a .png.json sidecar of what was drawn where) and --measure-frames (the
// UI thread's CPU time per frame, optionally with a training run going on; used by
// scripts/bench-studio.sh). Driven by the main loop, on the UI thread.
#pragma once

#include <string>
#include <vector>

namespace mrta::studio {

class Platform;
class Studio;

struct CaptureOptions {
  std::string screenshot;     ///< PNG to write, then exit ("" = none)
  double captureDelayS = 0;   ///< --screenshot: wait this many seconds first (live charts)
  int measureFrames = 0;      ///< frames to measure, then exit (0 = none)
  bool measureTrain = false;  ///< --measure-frames: with a training run in a temporary directory
  std::string measureOut;     ///< --measure-frames: also write the figures as JSON here

  /// Rendering for a file or a measurement, not for a person (no vsync).
  bool Offline() const { return !screenshot.empty() || measureFrames > 0; }
};

/// Whether the main loop goes on after a frame.
enum class AfterFrame { kContinue, kStop };

class Capture {
 public:
  explicit Capture(CaptureOptions options);
  /// Removes the measurement's training directory.
  ~Capture();

  /// Before the first frame: starts the measurement's training run; "" or the problem.
  std::string Start(Studio& studio);
  /// A frame begins (after the input events are read).
  void BeginFrame();
  /// The frame is rendered, not yet swapped: times it, writes the screenshot when due.
  /// kStop when the loop should end; a failure sets `*exitCode`.
  AfterFrame EndFrame(Platform& platform, const Studio& studio, int* exitCode);
  /// After the loop: prints (and writes) the figures and stops the measurement's training.
  void Finish(Studio& studio);

 private:
  CaptureOptions m_options;
  std::string m_trainDir;  // the measurement's training run ("" = none)
  double m_startedMs = 0;
  int m_frame = 0;
  bool m_measuring = false;
  double m_cpu0 = 0, m_wall0 = 0;  // at the start of this frame, ms
  std::vector<double> m_cpuMs, m_wallMs;
  std::vector<double> m_costs;  // the shown plan's cost at each measured frame
  std::vector<int> m_trainingSteps;  // the training dashboard's steps at each measured frame
};

}  // namespace mrta::studio
