#include "panels/uav_table.h"

#include <cstdio>

#include <imgui.h>

#include "draw/map_view.h"

namespace mrta::studio {

void UavTablePanel::Draw(StudioModel& model) {
  const Plan* plan = model.ShownPlan();
  const double timeH = model.playback.timeH;
  model.mapRequests.highlightUav = -1;
  if (!plan) {
    ImGui::TextDisabled("no mission");
    return;
  }
  const sim::Fleet& f = plan->problem->scenario().fleet;
  if (!ImGui::BeginTable("uavs", 6, ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY | ImGuiTableFlags_BordersInnerV |
                                        ImGuiTableFlags_Resizable)) {
    return;
  }
  ImGui::TableSetupScrollFreeze(0, 1);
  ImGui::TableSetupColumn("UAV", ImGuiTableColumnFlags_WidthFixed, 40);
  ImGui::TableSetupColumn("doing", ImGuiTableColumnFlags_WidthFixed, 80);
  ImGui::TableSetupColumn("range", ImGuiTableColumnFlags_WidthStretch);
  ImGui::TableSetupColumn("payload", ImGuiTableColumnFlags_WidthStretch);
  ImGui::TableSetupColumn("tours", ImGuiTableColumnFlags_WidthFixed, 38);
  ImGui::TableSetupColumn("kits", ImGuiTableColumnFlags_WidthFixed, 32);
  ImGui::TableHeadersRow();
  ImGuiListClipper clipper;
  clipper.Begin(plan->timeline->NumRobots());
  while (clipper.Step()) {
    for (int r = clipper.DisplayStart; r < clipper.DisplayEnd; ++r) {
      const UavState u = UavStateAt(*plan, r, timeH);
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::PushID(r);
      ImGui::ColorButton("##c", ImGui::ColorConvertU32ToFloat4(colors::Uav(r)), ImGuiColorEditFlags_NoTooltip,
                         ImVec2(12, 12));
      ImGui::SameLine();
      ImGui::Text("%d", r);
      ImGui::TableNextColumn();
      char doing[32];
      if (u.target < 0) std::snprintf(doing, sizeof doing, "depot");
      else if (u.target == 0) std::snprintf(doing, sizeof doing, u.flying ? "-> depot" : "depot");
      else std::snprintf(doing, sizeof doing, u.flying ? "-> task %d" : "at %d", u.target);
      // A click centres the map on the UAV and selects it (its whole tour stays drawn);
      // a second click lets it go.
      int& selected = model.mapRequests.selectedUav;
      if (ImGui::Selectable(doing, selected == r, ImGuiSelectableFlags_SpanAllColumns)) {
        model.mapRequests.centerOn = {u.x, u.y};
        selected = selected == r ? -1 : r;
      }
      if (ImGui::IsItemHovered()) model.mapRequests.highlightUav = r;
      ImGui::TableNextColumn();
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f km", u.rangeLeftKm);
      ImGui::ProgressBar(static_cast<float>(u.rangeLeftKm / f.rangeKm), ImVec2(-1, 0), buf);
      ImGui::TableNextColumn();
      std::snprintf(buf, sizeof buf, "%d", u.payloadLeft);
      ImGui::ProgressBar(static_cast<float>(u.payloadLeft) / f.capacity, ImVec2(-1, 0), buf);
      ImGui::TableNextColumn();
      ImGui::Text("%d", u.tours);
      ImGui::TableNextColumn();
      ImGui::Text("%d", u.delivered);
      ImGui::PopID();
    }
  }
  ImGui::EndTable();
}

}  // namespace mrta::studio
