#include "draw/charts.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace mrta::studio {

namespace {

/// A "nice" tick step for a range: 1, 2 or 5 times a power of ten.
double NiceStep(double range, int ticks) {
  const double raw = range / std::max(1, ticks);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

void FormatValue(char* buf, size_t n, double v) {
  const double a = std::fabs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e5)) std::snprintf(buf, n, "%.2e", v);
  else if (a >= 100) std::snprintf(buf, n, "%.0f", v);
  else std::snprintf(buf, n, "%.4g", v);
}

}  // namespace

void LineChart(const char* id, const char* title, const std::vector<const Series*>& series, ImVec2 size,
               const std::vector<double>& events, const char* xLabel) {
  ImGui::PushID(id);
  if (size.x <= 0) size.x = ImGui::GetContentRegionAvail().x;
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton("chart", size);
  const bool hovered = ImGui::IsItemHovered();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p1(p0.x + size.x, p0.y + size.y);
  dl->AddRectFilled(p0, p1, ImGui::GetColorU32(ImGuiCol_FrameBg), 4);
  const ImU32 text = ImGui::GetColorU32(ImGuiCol_Text);
  const ImU32 grid = ImGui::GetColorU32(ImGuiCol_Border);
  dl->AddText(ImVec2(p0.x + 6, p0.y + 3), text, title);

  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const Series* s : series) {
    for (size_t i = 0; i < s->x.size() && i < s->y.size(); ++i) {
      if (!std::isfinite(s->y[i])) continue;
      xmin = std::min(xmin, s->x[i]), xmax = std::max(xmax, s->x[i]);
      ymin = std::min(ymin, s->y[i]), ymax = std::max(ymax, s->y[i]);
    }
  }
  const float left = 58, right = 10, top = 22, bottom = 20;
  const ImVec2 a(p0.x + left, p0.y + top), b(p1.x - right, p1.y - bottom);
  if (!(xmin <= xmax) || b.x - a.x < 20 || b.y - a.y < 20) {
    dl->AddText(ImVec2(p0.x + left, p0.y + size.y / 2 - 7), ImGui::GetColorU32(ImGuiCol_TextDisabled), "no data yet");
    ImGui::PopID();
    return;
  }
  if (xmax - xmin < 1e-12) xmax = xmin + 1;
  if (ymax - ymin < 1e-12) {
    const double pad = std::max(1e-6, std::fabs(ymax) * 0.05);
    ymin -= pad, ymax += pad;
  }
  const double ypad = (ymax - ymin) * 0.06;
  ymin -= ypad, ymax += ypad;
  auto sx = [&](double x) { return static_cast<float>(a.x + (x - xmin) / (xmax - xmin) * (b.x - a.x)); };
  auto sy = [&](double y) { return static_cast<float>(b.y - (y - ymin) / (ymax - ymin) * (b.y - a.y)); };

  // Grid and tick labels.
  char buf[48];
  const double ys = NiceStep(ymax - ymin, 4);
  // Integer tick counters: a float loop could stall when the step is below one ulp.
  const double y0 = std::ceil(ymin / ys);
  for (int i = 0; i < 50 && (y0 + i) * ys <= ymax; ++i) {
    const double y = (y0 + i) * ys;
    dl->AddLine(ImVec2(a.x, sy(y)), ImVec2(b.x, sy(y)), grid, 1);
    FormatValue(buf, sizeof buf, std::fabs(y) < ys * 1e-6 ? 0.0 : y);
    const ImVec2 ts = ImGui::CalcTextSize(buf);
    dl->AddText(ImVec2(a.x - ts.x - 4, sy(y) - ts.y / 2), text, buf);
  }
  const double xs = NiceStep(xmax - xmin, 5);
  const double x0 = std::ceil(xmin / xs);
  for (int i = 0; i < 50 && (x0 + i) * xs <= xmax; ++i) {
    const double x = (x0 + i) * xs;
    dl->AddLine(ImVec2(sx(x), b.y), ImVec2(sx(x), b.y + 3), text, 1);
    FormatValue(buf, sizeof buf, x);
    const ImVec2 ts = ImGui::CalcTextSize(buf);
    dl->AddText(ImVec2(sx(x) - ts.x / 2, b.y + 3), text, buf);
  }
  dl->PushClipRect(a, b, true);
  for (double e : events) {
    const float x = sx(e);
    for (float y = a.y; y < b.y; y += 8) dl->AddLine(ImVec2(x, y), ImVec2(x, std::min(b.y, y + 4)), IM_COL32(255, 170, 0, 200), 1.5f);
  }
  // Series: a min/max envelope per pixel column when there are more points than pixels.
  const int columns = std::max(1, static_cast<int>(b.x - a.x));
  std::vector<ImVec2> pts;
  for (const Series* s : series) {
    const size_t n = std::min(s->x.size(), s->y.size());
    pts.clear();
    if (n > static_cast<size_t>(2 * columns)) {
      int col = -1;
      double lo = 0, hi = 0;
      auto flush = [&]() {
        if (col < 0) return;
        pts.push_back(ImVec2(a.x + col, sy(lo)));
        if (hi != lo) pts.push_back(ImVec2(a.x + col, sy(hi)));
      };
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s->y[i])) continue;
        const int c = std::clamp(static_cast<int>(sx(s->x[i]) - a.x), 0, columns - 1);
        if (c != col) {
          flush();
          col = c, lo = hi = s->y[i];
        } else {
          lo = std::min(lo, s->y[i]), hi = std::max(hi, s->y[i]);
        }
      }
      flush();
    } else {
      for (size_t i = 0; i < n; ++i) {
        if (std::isfinite(s->y[i])) pts.push_back(ImVec2(sx(s->x[i]), sy(s->y[i])));
      }
    }
    if (pts.size() >= 2) dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), s->color, 0, 1.6f);
    if (n <= 60) {
      for (const ImVec2& p : pts) dl->AddCircleFilled(p, 2.5f, s->color);
    }
  }
  dl->PopClipRect();

  // Legend, top right.
  float lx = b.x;
  for (auto it = series.rbegin(); it != series.rend(); ++it) {
    const ImVec2 ts = ImGui::CalcTextSize((*it)->name.c_str());
    lx -= ts.x + 22;
    dl->AddRectFilled(ImVec2(lx, p0.y + 8), ImVec2(lx + 12, p0.y + 12), (*it)->color);
    dl->AddText(ImVec2(lx + 15, p0.y + 3), text, (*it)->name.c_str());
  }

  // Hover: the value of every series at the nearest x.
  if (hovered) {
    const double hx = xmin + (ImGui::GetIO().MousePos.x - a.x) / (b.x - a.x) * (xmax - xmin);
    dl->AddLine(ImVec2(sx(hx), a.y), ImVec2(sx(hx), b.y), ImGui::GetColorU32(ImGuiCol_TextDisabled), 1);
    ImGui::BeginTooltip();
    ImGui::Text("%s %.4g", xLabel && *xLabel ? xLabel : "x", hx);
    for (const Series* s : series) {
      const size_t n = std::min(s->x.size(), s->y.size());
      if (n == 0) continue;
      const size_t i = static_cast<size_t>(std::lower_bound(s->x.begin(), s->x.begin() + n, hx) - s->x.begin());
      const size_t j = i >= n ? n - 1 : (i > 0 && hx - s->x[i - 1] < s->x[i] - hx ? i - 1 : i);
      ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(s->color), "%s: %.5g", s->name.c_str(), s->y[j]);
    }
    ImGui::EndTooltip();
  }
  ImGui::PopID();
}

}  // namespace mrta::studio
