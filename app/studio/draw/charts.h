// Line charts drawn with ImGui's draw list (Debian has no ImPlot): axes with ticks, a
// legend, vertical event markers, and a hover read-out. Long series are reduced to a
// min/max envelope per pixel column, so a chart costs O(width) to draw.
#pragma once

#include <string>
#include <vector>

#include <imgui.h>

namespace mrta::studio {

struct Series {
  std::string name;
  ImU32 color = IM_COL32(80, 160, 255, 255);
  std::vector<double> x, y;
};

/// Draws a chart of `series` in a box of `size` (width -1 = available width).
/// `events` are x positions marked by dashed vertical lines (e.g. baseline replacements).
void LineChart(const char* id, const char* title, const std::vector<const Series*>& series, ImVec2 size,
               const std::vector<double>& events = {}, const char* xLabel = "");

}  // namespace mrta::studio
