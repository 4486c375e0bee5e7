#include "panels/playback.h"

#include <algorithm>

#include <imgui.h>

#include "panels/widgets.h"

namespace mrta::studio {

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
