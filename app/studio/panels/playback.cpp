#include "panels/playback.h"

#include <algorithm>

#include <imgui.h>

#include "panels/widgets.h"

namespace mrta::studio {

namespace {

constexpr ImU32 kReportMark = IM_COL32(80, 220, 255, 230);
constexpr ImU32 kLossMark = IM_COL32(255, 70, 60, 255);

/// Marks on the time slider just drawn: a tick at each victim's report (dynamic missions)
/// and a taller one at each UAV loss, where ImGui's slider puts the grab for that time.
void DrawEventMarks(const sim::Scenario& scenario, double endH) {
  if (!scenario.Dynamic() || endH <= 0) return;
  const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
  const float grab = ImGui::GetStyle().GrabMinSize, pad = 2.0f;  // imgui_widgets.cpp's slider geometry
  const float x0 = lo.x + pad + 0.5f * grab, width = std::max(1.0f, hi.x - lo.x - 2 * pad - grab);
  const auto xAt = [&](double tH) { return x0 + width * static_cast<float>(std::clamp(tH / endH, 0.0, 1.0)); };
  ImDrawList* dl = ImGui::GetWindowDrawList();
  for (const sim::Task& task : scenario.tasks) {
    if (task.releaseH > 0) dl->AddLine(ImVec2(xAt(task.releaseH), lo.y), ImVec2(xAt(task.releaseH), lo.y + 5), kReportMark, 1.5f);
  }
  for (const sim::Loss& loss : scenario.losses) {
    const float x = xAt(loss.timeH);
    dl->AddLine(ImVec2(x, lo.y - 2), ImVec2(x, hi.y + 2), kLossMark, 2.5f);
  }
  if (ImGui::IsItemHovered()) {
    int reported = 0;
    for (const sim::Task& task : scenario.tasks) reported += task.releaseH > 0;
    ImGui::SetTooltip("%d victims reported during the mission (blue ticks), %zu UAV losses (red)", reported,
                      scenario.losses.size());
  }
}

}  // namespace

void PlaybackPanel::Draw(StudioModel& model) {
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(380, io.DisplaySize.y - 118), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(std::max(400.0f, io.DisplaySize.x - 380 - 480), 108), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Playback", &model.windows[Window::kPlayback])) {
    ImGui::End();
    return;
  }
  NoteWindowRect(&model.freeRegion);
  Playback& pb = model.playback;
  const Plan* plan = model.ShownPlan();
  const double endH = plan ? plan->timeline->EndH() : 1.0;
  ImGui::BeginDisabled(!plan);
  if (ImGui::Button("|<")) pb.timeH = 0;
  ImGui::SameLine();
  if (ImGui::Button("< step") && plan) pb.Step(*plan, Playback::Direction::kBack);
  ImGui::SameLine();
  if (ImGui::Button(pb.playing ? "Pause" : "Play", ImVec2(60, 0))) {
    if (!pb.playing && pb.timeH >= endH) pb.timeH = 0;
    pb.playing = !pb.playing;
  }
  ImGui::SameLine();
  if (ImGui::Button("step >") && plan) pb.Step(*plan, Playback::Direction::kForward);
  ImGui::SameLine();
  if (ImGui::Button(">|")) pb.timeH = endH, pb.playing = false;
  ImGui::SameLine();
  ImGui::SetNextItemWidth(160);
  ImGui::SliderFloat("speed", &pb.speed, 0.1f, 100.0f, "%.1fx", ImGuiSliderFlags_Logarithmic);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("1x = one mission minute per second");
  ImGui::SameLine();
  ImGui::Text("t = %s", FormatTime(pb.timeH).c_str());
  float t = static_cast<float>(pb.timeH);
  ImGui::SetNextItemWidth(-1);
  if (ImGui::SliderFloat("##time", &t, 0.0f, static_cast<float>(endH), "%.4f h")) pb.timeH = t, pb.playing = false;
  DrawEventMarks(model.doc.scenario(), endH);
  if (plan) {
    const int d = plan->timeline->DecisionsUpTo(pb.timeH);
    const auto& ds = plan->timeline->Decisions();
    if (d > 0) {
      const sim::Decision& last = ds[d - 1];
      ImGui::TextDisabled("decision %d / %zu: UAV %d -> %s %d at %.4f h", d, ds.size(), last.robot,
                          last.node == 0 ? "depot" : "task", last.node, last.timeH);
    } else {
      ImGui::TextDisabled("decision 0 / %zu", ds.size());
    }
  }
  ImGui::EndDisabled();
  ImGui::End();
}

}  // namespace mrta::studio
