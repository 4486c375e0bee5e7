// The desktop platform: a GLFW 3.3 window with an OpenGL 3.3 core context, and Dear
// ImGui's GLFW and OpenGL3 backends.
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <cstdio>
#include <filesystem>

#include "platform/platform.h"

namespace mrta::studio {

struct Platform::Impl {
  GLFWwindow* window = nullptr;
};

Platform::Platform(std::unique_ptr<Impl> impl) : m_impl(std::move(impl)) {}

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

Platform::~Platform() {
  glfwDestroyWindow(m_impl->window);
  glfwTerminate();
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

void Platform::ShutdownImGui() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
}

bool Platform::ShouldClose() const { return glfwWindowShouldClose(m_impl->window); }

void Platform::PollEvents() { glfwPollEvents(); }

void Platform::NewFrame() {
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
}

void Platform::Render(ImDrawData* drawData) {
  int width, height;
  glfwGetFramebufferSize(m_impl->window, &width, &height);
  glViewport(0, 0, width, height);
  glClearColor(0.15f, 0.17f, 0.2f, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(drawData);
}

void Platform::Finish() { glFinish(); }

void Platform::FramebufferSize(int* width, int* height) const { glfwGetFramebufferSize(m_impl->window, width, height); }

std::vector<unsigned char> Platform::ReadRgb(int width, int height) {
  std::vector<unsigned char> pixels(static_cast<size_t>(width) * height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  // OpenGL's rows run bottom-up; images' top-down. Alpha is dropped (the frame is opaque).
  std::vector<unsigned char> rgb(static_cast<size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    const unsigned char* src = &pixels[static_cast<size_t>(height - 1 - y) * width * 4];
    unsigned char* dst = &rgb[static_cast<size_t>(y) * width * 3];
    for (int x = 0; x < width; ++x) dst[3 * x] = src[4 * x], dst[3 * x + 1] = src[4 * x + 1], dst[3 * x + 2] = src[4 * x + 2];
  }
  return rgb;
}

void Platform::SwapBuffers() { glfwSwapBuffers(m_impl->window); }

void Platform::Hide() { glfwHideWindow(m_impl->window); }

}  // namespace mrta::studio
