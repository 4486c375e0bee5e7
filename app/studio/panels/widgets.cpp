#include "panels/widgets.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "studio_model.h"

namespace mrta::studio {

void Section(const char* title) {
  ImGui::Spacing();
  ImGui::TextDisabled("%s", title);
  ImGui::Separator();
}

std::string FormatTime(double h) {
  char buf[32];
  const double m = h * 60.0;
  std::snprintf(buf, sizeof buf, "%.3f h (%d:%04.1f)", h, static_cast<int>(m), std::fmod(m, 1.0) * 60.0);
  return buf;
}

void ApplyTheme(const std::string& theme) {
  if (theme == "light") ImGui::StyleColorsLight();
  else if (theme == "classic") ImGui::StyleColorsClassic();
  else ImGui::StyleColorsDark();
  ImGuiStyle& s = ImGui::GetStyle();
  s.WindowRounding = 6;
  s.FrameRounding = 4;
  s.GrabRounding = 4;
  s.Colors[ImGuiCol_WindowBg].w = 0.94f;
}

void NoteWindowRect(FreeRegion* region) {
  const ImVec2 p = ImGui::GetWindowPos(), sz = ImGui::GetWindowSize();
  const ImVec2 d = ImGui::GetIO().DisplaySize;
  if (ImGui::IsWindowCollapsed()) return;
  if (p.x + sz.x < d.x * 0.45f) region->left = std::max(region->left, p.x + sz.x);
  else if (p.x > d.x * 0.55f) region->right = std::min(region->right, p.x);
  else if (p.y > d.y * 0.6f) region->bottom = std::min(region->bottom, p.y);
}

}  // namespace mrta::studio
