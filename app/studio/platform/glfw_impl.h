// The window behind Platform for the platforms built on GLFW (the desktop and Emscripten's
// GLFW port); private to platform/.
#pragma once

#include <GLFW/glfw3.h>

#include "platform/platform.h"

namespace mrta::studio {

struct Platform::Impl {
  GLFWwindow* window = nullptr;
};

}  // namespace mrta::studio
