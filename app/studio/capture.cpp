#include "capture.h"

#include <nlohmann/json.hpp>
#include <stb/stb_image_write.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cli_options.h"
#include "mrta/infer/policy.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "platform/platform.h"
#include "studio.h"
#include "studio_json.h"

namespace mrta::studio {

namespace fs = std::filesystem;

namespace {

/// A screenshot waits at most this long for the mission to be planned, a measurement
/// this long for the studio (and the trainer) to be ready.
constexpr double kScreenshotTimeoutS = 120;
constexpr double kMeasureTimeoutS = 600;

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

double WallMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Writes RGB rows as a PNG through the project's one writer (sim::WriteFileAtomic).
bool WritePng(const std::string& path, int width, int height, const std::vector<unsigned char>& rgb, std::string* error) {
  std::string png;
  const auto append = [](void* to, void* data, int size) { static_cast<std::string*>(to)->append(static_cast<const char*>(data), size); };
  if (!stbi_write_png_to_func(append, &png, width, height, 3, rgb.data(), width * 3)) {
    *error = path + ": cannot encode the PNG";
    return false;
  }
  try {
    sim::WriteFileAtomic(path, png);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  return true;
}

}  // namespace

Capture::Capture(CaptureOptions options) : m_options(std::move(options)) {}

Capture::~Capture() {
  if (m_trainDir.empty()) return;
  std::error_code ec;
  fs::remove_all(m_trainDir, ec);
}

std::string Capture::Start(Studio& studio) {
  // Nothing is written onto what the studio read: the scenario, the policy, the settings.
  const StudioModel& model = studio.model();
  std::vector<app::NamedPath> inputs = {{"--scenario", model.doc.path()},
                                        {"the settings", model.settingsDir + "/settings.ini"}};
  try {
    if (const PolicyList::Entry* e = model.policies.current()) {
      if (const std::optional<infer::NetworkSpec> network = infer::ParseNetworkSpec(e->spec)) {
        inputs.push_back({"--policy", network->path});
      }
    }
  } catch (const std::exception&) {
    // A bad spec is the planner's to report.
  }
  std::vector<app::NamedPath> outputs = {{"--measure-out", m_options.measureOut}};
  if (!m_options.screenshot.empty()) {
    outputs.push_back({"--screenshot", m_options.screenshot});
    outputs.push_back({"--screenshot's sidecar", m_options.screenshot + ".json"});
  }
  const std::string overwrite = app::OutputOverInput(outputs, inputs);
  if (!overwrite.empty()) return overwrite;
  if (m_options.measureFrames > 0 && m_options.measureTrain) {
    m_trainDir = (fs::temp_directory_path() / ("mrta-studio-measure-" + std::to_string(::getpid()))).string();
    fs::remove_all(m_trainDir);
    studio.training().SetRunDir(m_trainDir);
    const std::string problem = studio.training().StartNew();
    if (!problem.empty()) return "training: " + problem;
  }
  m_startedMs = WallMs();
  return "";
}

void Capture::BeginFrame() {
  m_cpu0 = ThreadCpuMs();
  m_wall0 = WallMs();
}

AfterFrame Capture::EndFrame(Platform& platform, const Studio& studio, int* exitCode) {
  ++m_frame;
  if (m_measuring) {
    m_cpuMs.push_back(ThreadCpuMs() - m_cpu0);
    const Plan* shown = studio.model().ShownPlan();
    m_costs.push_back(shown ? shown->outcome.cost : 1e9);
    m_trainingSteps.push_back(studio.training().history().lastStep + 1);
    platform.Finish();
    m_wallMs.push_back(WallMs() - m_wall0);
  }
  const double elapsedS = (WallMs() - m_startedMs) / 1000;
  const std::string& png = m_options.screenshot;
  if (!png.empty() && studio.Settled() && m_frame > 5 && elapsedS >= m_options.captureDelayS) {
    int width, height;
    platform.FramebufferSize(&width, &height);
    std::string error;
    if (!WritePng(png, width, height, platform.ReadRgb(width, height), &error)) {
      std::fprintf(stderr, "mrta-studio: error: %s\n", error.c_str());
      *exitCode = 1;
    } else {
      try {
        sim::WriteFileAtomic(png + ".json", SidecarJson(studio));
        std::printf("wrote %s (%dx%d) and %s.json\n", png.c_str(), width, height, png.c_str());
      } catch (const std::exception& e) {
        std::fprintf(stderr, "mrta-studio: error: %s\n", e.what());
        *exitCode = 1;
      }
    }
    return AfterFrame::kStop;
  }
  if (!png.empty() && elapsedS > m_options.captureDelayS + kScreenshotTimeoutS) {
    std::fprintf(stderr, "mrta-studio: error: --screenshot: the mission was not planned within 120 s\n");
    *exitCode = 1;
    return AfterFrame::kStop;
  }
  if (m_options.measureFrames > 0 && !m_measuring) {
    // Start measuring once the mission is planned (and the trainer is stepping).
    const bool trainerReady = !m_options.measureTrain || studio.training().history().lastStep >= 0;
    if (studio.Settled() && trainerReady && m_frame > 10) m_measuring = true;
    if (elapsedS > kMeasureTimeoutS) {
      std::fprintf(stderr, "mrta-studio: error: --measure-frames: not ready within 600 s\n");
      *exitCode = 1;
      return AfterFrame::kStop;
    }
  }
  if (m_measuring && static_cast<int>(m_cpuMs.size()) >= m_options.measureFrames) return AfterFrame::kStop;
  return AfterFrame::kContinue;
}

void Capture::Finish(Studio& studio) {
  if (m_options.measureFrames <= 0) return;
  if (!m_cpuMs.empty()) {
    std::vector<double> sorted = m_cpuMs;
    std::sort(sorted.begin(), sorted.end());
    const double p90 = sorted[static_cast<size_t>(0.9 * (sorted.size() - 1))];
    const double medianCpu = sim::Median(m_cpuMs), medianWall = sim::Median(m_wallMs);
    const bool training = m_options.measureTrain && studio.training().running();
    std::printf("frames %zu: UI thread CPU per frame median %.2f ms, p90 %.2f ms, max %.2f ms; wall incl. glFinish median %.2f ms%s\n",
                m_cpuMs.size(), medianCpu, p90, sorted.back(), medianWall, training ? " (training running)" : "");
    if (!m_options.measureOut.empty()) {
      // The shown plan's cost through the frames: Improve plan lowers it as it runs.
      int drops = 0;
      for (size_t i = 1; i < m_costs.size(); ++i) drops += m_costs[i] < m_costs[i - 1];
      const ImprovedPlan* improved = studio.model().improved ? &*studio.model().improved : nullptr;
      nlohmann::json j = {{"frames", m_cpuMs.size()},      {"cpu_ms_median", medianCpu}, {"cpu_ms_p90", p90},
                          {"cpu_ms_max", sorted.back()},   {"wall_ms_median", medianWall}, {"training", training},
                          {"cost_first", m_costs.front()}, {"cost_last", m_costs.back()}, {"cost_drops", drops},
                          {"training_steps_first", m_trainingSteps.front()}, {"training_steps_last", m_trainingSteps.back()},
                          {"training_following", studio.training().following()},
                          {"improve_rollouts", improved ? improved->progress.rollouts : 0}};
      try {
        sim::WriteFileAtomic(m_options.measureOut, j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "mrta-studio: error: %s\n", e.what());
      }
    }
  }
  studio.training().Stop();
}

}  // namespace mrta::studio
