// The keys of the studio's shortcuts, named apart from any platform's key codes. One
// implementation per input backend: keys_glfw.cpp serves every platform that feeds Dear
// ImGui through its GLFW backend (the desktop, and Emscripten's GLFW port on the web).
#pragma once

namespace mrta::studio {

enum class Key { kA, kD, kF, kO, kP, kR, kS, kT, kU, kV, kY, kZ, kSpace, kLeft, kRight, kHome, kEscape, kDelete, kBackspace };

/// Whether a held key counts again at the platform's key-repeat rate.
enum class Repeat { kNo, kYes };

/// `key` went down this frame (with Repeat::kYes: or repeated). Needs an ImGui frame.
bool KeyPressed(Key key, Repeat repeat = Repeat::kNo);

}  // namespace mrta::studio
