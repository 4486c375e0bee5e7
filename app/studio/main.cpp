// mrta-studio: the desktop app (GLFW window, OpenGL 3.3, Dear ImGui). Besides the
// interactive mode it renders one frame to a PNG (--screenshot) and measures the UI
// thread's CPU time per frame (--measure-frames), optionally with training running.
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <imgui_internal.h>  // ErrorCheckEndFrameRecover
#include <stb/stb_image_write.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "mrta/infer/blas.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "studio.h"

namespace {

namespace fs = std::filesystem;

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

double WallMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Reads the back buffer and writes it as a PNG (atomically: a temporary file, renamed).
bool WritePng(const std::string& path, int width, int height, std::string* error) {
  std::vector<unsigned char> pixels(static_cast<size_t>(width) * height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  // OpenGL's rows run bottom-up; PNG's top-down. Force opaque alpha.
  std::vector<unsigned char> rgb(static_cast<size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    const unsigned char* src = &pixels[static_cast<size_t>(height - 1 - y) * width * 4];
    unsigned char* dst = &rgb[static_cast<size_t>(y) * width * 3];
    for (int x = 0; x < width; ++x) dst[3 * x] = src[4 * x], dst[3 * x + 1] = src[4 * x + 1], dst[3 * x + 2] = src[4 * x + 2];
  }
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  if (!stbi_write_png(tmp.c_str(), width, height, 3, rgb.data(), width * 3)) {
    *error = path + ": cannot write the PNG";
    std::remove(tmp.c_str());
    return false;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    *error = path + ": " + ec.message();
    return false;
  }
  return true;
}

void LoadFont(float size) {
  ImGuiIO& io = ImGui::GetIO();
  for (const char* path : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"}) {
    if (fs::exists(path)) {
      io.Fonts->AddFontFromFileTTF(path, size);
      return;
    }
  }
  io.Fonts->AddFontDefault();
}

}  // namespace

int main(int argc, char** argv) {
  mrta::infer::SingleThreadedBlas();  // as the trainer and mrta: the same products everywhere
  CLI::App app{"MRTA Studio: watch, edit and compare multi-robot task allocation missions, and train policies"};
  mrta::studio::StudioOptions options;
  std::string screenshot, size = "1600x900", measureOut;
  int measureFrames = 0;
  bool measureTrain = false;
  double captureDelay = 0, speed = 0;
  app.add_option("--scenario", options.scenario, "scenario file to open (.json, or .jsonl with --index)");
  app.add_option("--index", options.index, "scenario of a .jsonl dataset (0-based)");
  app.add_option("--generate", options.generate, "generate instead: GENERATOR:TASKS:UAVS:SEED (e.g. flood:1000:50:1)");
  app.add_option("--policy", options.policy, "policy spec: cam:FILE, am:FILE[,best=K], edf, slack, ...");
  app.add_option("--time", options.timeH, "start paused at this mission time (hours)");
  app.add_option("--speed", speed, "start playing at this speed (1 = a mission minute per second)");
  app.add_option("--screenshot", screenshot, "render one frame to this PNG and exit (also writes PNG.json)");
  app.add_option("--size", size, "window size WxH");
  app.add_option("--panel", options.panel, "panel in front: mission, editor, compare, training");
  app.add_option("--capture-delay", captureDelay, "--screenshot: wait this many seconds first (live charts)");
  app.add_option("--settings", options.settingsDir, "settings directory (default ~/.config/mrta-studio)");
  app.add_option("--assets", options.assetsDir, "assets directory (policies/)");
  app.add_option("--resume-run", options.resumeRun, "resume this training run directory at start");
  app.add_flag("--edit", options.edit, "start with the add-task tool");
  app.add_flag("--compare", options.compare, "run the policy comparison at start");
  app.add_option("--measure-frames", measureFrames, "measure the CPU time of this many frames, print it and exit");
  app.add_flag("--measure-train", measureTrain, "--measure-frames: with a training run going on (a temporary directory)");
  app.add_option("--measure-out", measureOut, "--measure-frames: also write the figures as JSON here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  options.ignoreMouse = !screenshot.empty();
  int width = 1600, height = 900;
  if (std::sscanf(size.c_str(), "%dx%d", &width, &height) != 2 || width < 320 || height < 240 || width > 8192 ||
      height > 8192) {
    std::fprintf(stderr, "mrta-studio: error: --size: expected WxH between 320x240 and 8192x8192, got '%s'\n", size.c_str());
    return 1;
  }
  if (!options.scenario.empty() && !fs::exists(options.scenario)) {
    std::fprintf(stderr, "mrta-studio: error: --scenario: %s: no such file\n", options.scenario.c_str());
    return 1;
  }

  glfwSetErrorCallback([](int code, const char* text) { std::fprintf(stderr, "mrta-studio: GLFW %d: %s\n", code, text); });
  if (!glfwInit()) {
    std::fprintf(stderr, "mrta-studio: error: cannot initialise GLFW (is there a display? try xvfb-run)\n");
    return 2;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  GLFWwindow* window = glfwCreateWindow(width, height, "MRTA Studio", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "mrta-studio: error: cannot open an OpenGL 3.3 window\n");
    glfwTerminate();
    return 2;
  }
  glfwMakeContextCurrent(window);
  const bool offline = !screenshot.empty() || measureFrames > 0;
  glfwSwapInterval(offline ? 0 : 1);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  int exitCode = 0;
  {
    mrta::studio::Studio studio(options);
    LoadFont(studio.settings().fontSize);
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 330");
    if (speed > 0) studio.Play(speed);

    std::string measureDir;
    if (measureFrames > 0 && measureTrain) {
      measureDir = (fs::temp_directory_path() / ("mrta-studio-measure-" + std::to_string(::getpid()))).string();
      fs::remove_all(measureDir);
      std::snprintf(studio.training().runDir(), 512, "%s", measureDir.c_str());
      const std::string problem = studio.training().StartNew();
      if (!problem.empty()) {
        std::fprintf(stderr, "mrta-studio: error: training: %s\n", problem.c_str());
        return 1;
      }
    }
    const double started = WallMs();
    std::vector<double> cpu, wall;
    bool measuring = false;
    int frame = 0;
    while (!glfwWindowShouldClose(window) && !studio.quitRequested()) {
      glfwPollEvents();
      const double c0 = ThreadCpuMs(), w0 = WallMs();
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      try {
        studio.Frame();
      } catch (const std::exception& e) {
        // Nothing a frame does should throw; if it does, say so and keep the session.
        studio.ShowError(std::string("unexpected error: ") + e.what());
        ImGui::ErrorCheckEndFrameRecover(nullptr);
      }
      ImGui::Render();
      int fbw, fbh;
      glfwGetFramebufferSize(window, &fbw, &fbh);
      glViewport(0, 0, fbw, fbh);
      glClearColor(0.15f, 0.17f, 0.2f, 1);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      ++frame;
      if (measuring) {
        cpu.push_back(ThreadCpuMs() - c0);
        glFinish();
        wall.push_back(WallMs() - w0);
      }
      if (!screenshot.empty() && studio.Settled() && frame > 5 && (WallMs() - started) / 1000 >= captureDelay) {
        std::string error;
        if (!WritePng(screenshot, fbw, fbh, &error)) {
          std::fprintf(stderr, "mrta-studio: error: %s\n", error.c_str());
          exitCode = 1;
        } else {
          mrta::sim::WriteFileAtomic(screenshot + ".json", studio.SidecarJson());
          std::printf("wrote %s (%dx%d) and %s.json\n", screenshot.c_str(), fbw, fbh, screenshot.c_str());
        }
        break;
      }
      if (!screenshot.empty() && (WallMs() - started) / 1000 > captureDelay + 120) {
        std::fprintf(stderr, "mrta-studio: error: --screenshot: the mission was not planned within 120 s\n");
        exitCode = 1;
        break;
      }
      if (measureFrames > 0 && !measuring) {
        // Start measuring once the mission is planned (and the trainer is stepping).
        const bool trainerReady = !measureTrain || studio.training().history().lastStep >= 0;
        if (studio.Settled() && trainerReady && frame > 10) measuring = true;
        if ((WallMs() - started) / 1000 > 600) {
          std::fprintf(stderr, "mrta-studio: error: --measure-frames: not ready within 600 s\n");
          exitCode = 1;
          break;
        }
      }
      if (measuring && static_cast<int>(cpu.size()) >= measureFrames) break;
      glfwSwapBuffers(window);
    }
    if (measureFrames > 0 && !cpu.empty()) {
      std::vector<double> sorted = cpu;
      std::sort(sorted.begin(), sorted.end());
      const double p90 = sorted[static_cast<size_t>(0.9 * (sorted.size() - 1))];
      const double medianCpu = mrta::sim::Median(cpu), medianWall = mrta::sim::Median(wall);
      const bool training = measureTrain && studio.training().running();
      std::printf("frames %zu: UI thread CPU per frame median %.2f ms, p90 %.2f ms, max %.2f ms; wall incl. glFinish median %.2f ms%s\n",
                  cpu.size(), medianCpu, p90, sorted.back(), medianWall, training ? " (training running)" : "");
      if (!measureOut.empty()) {
        char buf[512];
        std::snprintf(buf, sizeof buf,
                      "{\"frames\":%zu,\"cpu_ms_median\":%.3f,\"cpu_ms_p90\":%.3f,\"cpu_ms_max\":%.3f,\"wall_ms_median\":%.3f,"
                      "\"training\":%s}\n",
                      cpu.size(), medianCpu, p90, sorted.back(), medianWall, training ? "true" : "false");
        mrta::sim::WriteFileAtomic(measureOut, buf);
      }
    }
    if (measureFrames > 0) studio.training().Stop();
    glfwHideWindow(window);  // the teardown below may wait for a training step
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    // Studio's destructor stops the trainer and saves the settings.
  }
  ImGui::DestroyContext();
  if (measureFrames > 0 && measureTrain) {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("mrta-studio-measure-" + std::to_string(::getpid())), ec);
  }
  glfwDestroyWindow(window);
  glfwTerminate();
  return exitCode;
}
