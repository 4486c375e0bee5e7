// Small pieces the panels share: a section heading, time formatting, the theme, enum
// combo boxes and radio buttons, and the note each panel window leaves of the screen it
// covers. Dear ImGui only; call on the UI thread inside a frame.
#pragma once

#include <string>

#include <imgui.h>

namespace mrta::studio {

struct FreeRegion;

/// Text colours of problems and of notices.
inline const ImVec4 kErrorText(1, 0.45f, 0.4f, 1);
inline const ImVec4 kNoticeText(1, 0.8f, 0.3f, 1);

/// A section heading (ImGui 1.86 has no SeparatorText).
void Section(const char* title);
/// "0.250 h (15:00.0)": hours, then minutes:seconds.
std::string FormatTime(double h);
/// Dark, light or classic colours (settings' theme names) and the studio's rounding.
void ApplyTheme(const std::string& theme);
/// Notes the current window's rectangle in `region`: a window at the left, right or
/// bottom edge narrows the part of the map no panel covers.
void NoteWindowRect(FreeRegion* region);

/// A combo box over an enum whose values are 0, 1, ... in the order of `items` (ImGui's
/// "a\0b\0" list); returns true when the choice changed.
template <class Enum>
bool EnumCombo(const char* label, Enum* value, const char* items) {
  int i = static_cast<int>(*value);
  const bool changed = ImGui::Combo(label, &i, items);
  if (changed) *value = static_cast<Enum>(i);
  return changed;
}

/// A radio button that selects `option`; returns true when clicked.
template <class Enum>
bool EnumRadio(const char* label, Enum* value, Enum option) {
  const bool clicked = ImGui::RadioButton(label, *value == option);
  if (clicked) *value = option;
  return clicked;
}

}  // namespace mrta::studio
