// What the platforms running Dear ImGui's GLFW and OpenGL3 backends share (the desktop's
// platform_glfw.cpp and the web's platform_emscripten.cpp): the backends' frame, drawing
// into the back buffer, reading it back. Each platform's own file opens the window and
// handles events, fonts and presentation.
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include "platform/gl.h"
#include "platform/glfw_impl.h"

namespace mrta::studio {

Platform::Platform(std::unique_ptr<Impl> impl) : m_impl(std::move(impl)) {}

Platform::~Platform() {
  glfwDestroyWindow(m_impl->window);
  glfwTerminate();
}

void Platform::ShutdownImGui() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
}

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

}  // namespace mrta::studio
