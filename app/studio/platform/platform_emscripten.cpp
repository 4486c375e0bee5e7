// The web platform: Emscripten's GLFW port on the page's <canvas id="canvas">, a WebGL 2
// context (OpenGL ES 3), and Dear ImGui's GLFW and OpenGL3 backends (ES 3 shaders; their
// frame and drawing: platform_glfw_gl.cpp). The browser presents each frame when the main
// loop's callback returns: SwapBuffers has nothing to do, and the window never closes.
// The canvas follows the size of the page.
#include <GLFW/glfw3.h>
#include <emscripten/html5.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "platform/glfw_impl.h"

namespace mrta::studio {

namespace {

/// Where the page's loader puts the desktop's font (DejaVu Sans) before main() runs.
constexpr const char* kFontPath = "/fonts/DejaVuSans.ttf";

}  // namespace

std::unique_ptr<Platform> Platform::Open(const WindowOptions& options, std::string* error) {
  glfwSetErrorCallback([](int code, const char* text) { std::fprintf(stderr, "mrta-studio: GLFW %d: %s\n", code, text); });
  if (!glfwInit()) {
    *error = "cannot initialise GLFW on the canvas";
    return nullptr;
  }
  // The page's size, not the desktop window's default.
  double cssW = options.width, cssH = options.height;
  emscripten_get_element_css_size("#canvas", &cssW, &cssH);
  auto impl = std::make_unique<Impl>();
  impl->window = glfwCreateWindow(std::max(320, static_cast<int>(cssW)), std::max(240, static_cast<int>(cssH)),
                                  options.title.c_str(), nullptr, nullptr);
  if (!impl->window) {
    *error = "cannot create a WebGL 2 context (does this browser have WebGL 2?)";
    glfwTerminate();
    return nullptr;
  }
  glfwMakeContextCurrent(impl->window);
  return std::unique_ptr<Platform>(new Platform(std::move(impl)));
}

void Platform::LoadFont(float sizePx) {
  ImGuiIO& io = ImGui::GetIO();
  std::error_code ec;
  if (std::filesystem::exists(kFontPath, ec)) {
    io.Fonts->AddFontFromFileTTF(kFontPath, sizePx);
  } else {
    io.Fonts->AddFontDefault();
  }
}

void Platform::InitImGui() {
  ImGui_ImplGlfw_InitForOpenGL(m_impl->window, true);
  ImGui_ImplOpenGL3_Init("#version 300 es");
}

bool Platform::ShouldClose() const { return false; }

void Platform::PollEvents() {
  // Input arrives through the browser's event callbacks; only the page's size is polled.
  double cssW = 0, cssH = 0;
  if (emscripten_get_element_css_size("#canvas", &cssW, &cssH) != EMSCRIPTEN_RESULT_SUCCESS) return;
  const int w = std::max(320, static_cast<int>(std::lround(cssW))), h = std::max(240, static_cast<int>(std::lround(cssH)));
  int cw = 0, ch = 0;
  glfwGetWindowSize(m_impl->window, &cw, &ch);
  if (w != cw || h != ch) glfwSetWindowSize(m_impl->window, w, h);
}

void Platform::SwapBuffers() {}

void Platform::Hide() {}

}  // namespace mrta::studio
