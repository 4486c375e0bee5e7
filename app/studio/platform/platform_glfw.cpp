// The desktop platform: a GLFW 3.3 window with an OpenGL 3.3 core context, and Dear
// ImGui's GLFW and OpenGL3 backends (their frame and drawing: platform_glfw_gl.cpp).
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <cstdio>
#include <filesystem>

#include "platform/glfw_impl.h"

namespace mrta::studio {

std::unique_ptr<Platform> Platform::Open(const WindowOptions& options, std::string* error) {
  glfwSetErrorCallback([](int code, const char* text) { std::fprintf(stderr, "mrta-studio: GLFW %d: %s\n", code, text); });
  if (!glfwInit()) {
    *error = "cannot initialise GLFW (is there a display? try xvfb-run)";
    return nullptr;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  auto impl = std::make_unique<Impl>();
  impl->window = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (!impl->window) {
    *error = "cannot open an OpenGL 3.3 window";
    glfwTerminate();
    return nullptr;
  }
  glfwMakeContextCurrent(impl->window);
  glfwSwapInterval(options.sync == WindowOptions::Sync::kVsync ? 1 : 0);
  return std::unique_ptr<Platform>(new Platform(std::move(impl)));
}

void Platform::LoadFont(float sizePx) {
  ImGuiIO& io = ImGui::GetIO();
  for (const char* path : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"}) {
    if (std::filesystem::exists(path)) {
      io.Fonts->AddFontFromFileTTF(path, sizePx);
      return;
    }
  }
  io.Fonts->AddFontDefault();
}

void Platform::InitImGui() {
  ImGui_ImplGlfw_InitForOpenGL(m_impl->window, true);
  ImGui_ImplOpenGL3_Init("#version 330");
}

bool Platform::ShouldClose() const { return glfwWindowShouldClose(m_impl->window); }

void Platform::PollEvents() { glfwPollEvents(); }

void Platform::SwapBuffers() { glfwSwapBuffers(m_impl->window); }

void Platform::Hide() { glfwHideWindow(m_impl->window); }

}  // namespace mrta::studio
