// The window, its graphics context, input and presentation: everything the studio needs
// from the platform, behind one class with one source file per platform (CMake picks
// platform_glfw.cpp for the desktop). Dear ImGui's context is the caller's; the platform
// attaches its input and renderer backends to it. Call from the main thread only.
#pragma once

#include <memory>
#include <string>
#include <vector>

struct ImDrawData;

namespace mrta::studio {

/// How the window is opened.
struct WindowOptions {
  int width = 1600, height = 900;  ///< pixels
  std::string title = "MRTA Studio";
  enum class Sync { kVsync, kUnthrottled } sync = Sync::kVsync;  ///< kUnthrottled: offline rendering
};

class Platform {
 public:
  /// Opens the window and makes its context current; nullptr and `*error` if it cannot.
  static std::unique_ptr<Platform> Open(const WindowOptions& options, std::string* error);
  /// Closes the window (after ShutdownImGui).
  ~Platform();
  Platform(const Platform&) = delete;
  Platform& operator=(const Platform&) = delete;

  /// Adds the UI font of `sizePx` to ImGui's atlas (before the first frame).
  void LoadFont(float sizePx);
  /// Attaches the input and renderer backends to the current ImGui context.
  void InitImGui();
  /// Detaches them again (before the ImGui context goes).
  void ShutdownImGui();

  /// The user asked to close the window.
  bool ShouldClose() const;
  /// Reads input events.
  void PollEvents();
  /// Starts the backends' frame (call before ImGui::NewFrame).
  void NewFrame();
  /// Clears the back buffer and draws `drawData` (ImGui::GetDrawData()) into it.
  void Render(ImDrawData* drawData);
  /// Waits until the GPU has finished the frame's commands.
  void Finish();
  /// The back buffer's size in pixels.
  void FramebufferSize(int* width, int* height) const;
  /// The back buffer as RGB rows, top row first (`width` x `height` from FramebufferSize).
  std::vector<unsigned char> ReadRgb(int width, int height);
  /// Shows the frame.
  void SwapBuffers();
  /// Hides the window (teardown may take a while).
  void Hide();

 private:
  struct Impl;
  explicit Platform(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mrta::studio
