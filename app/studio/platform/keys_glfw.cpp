#include <GLFW/glfw3.h>
#include <imgui.h>

#include "platform/keys.h"

namespace mrta::studio {

namespace {

/// Dear ImGui 1.86 indexes its key state by the backend's key codes: GLFW's here.
int GlfwKey(Key key) {
  switch (key) {
    case Key::kA: return GLFW_KEY_A;
    case Key::kD: return GLFW_KEY_D;
    case Key::kF: return GLFW_KEY_F;
    case Key::kO: return GLFW_KEY_O;
    case Key::kP: return GLFW_KEY_P;
    case Key::kS: return GLFW_KEY_S;
    case Key::kT: return GLFW_KEY_T;
    case Key::kU: return GLFW_KEY_U;
    case Key::kV: return GLFW_KEY_V;
    case Key::kY: return GLFW_KEY_Y;
    case Key::kZ: return GLFW_KEY_Z;
    case Key::kR: return GLFW_KEY_R;
    case Key::kSpace: return GLFW_KEY_SPACE;
    case Key::kLeft: return GLFW_KEY_LEFT;
    case Key::kRight: return GLFW_KEY_RIGHT;
    case Key::kHome: return GLFW_KEY_HOME;
    case Key::kEscape: return GLFW_KEY_ESCAPE;
    case Key::kDelete: return GLFW_KEY_DELETE;
    case Key::kBackspace: return GLFW_KEY_BACKSPACE;
  }
  return GLFW_KEY_UNKNOWN;
}

}  // namespace

bool KeyPressed(Key key, Repeat repeat) { return ImGui::IsKeyPressed(GlfwKey(key), repeat == Repeat::kYes); }

}  // namespace mrta::studio
