#include "panels/mission.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include <imgui.h>

#include "mrta/sim/policy.h"
#include "panels/widgets.h"

namespace mrta::studio {

namespace {

/// Improve plan's button and how far its search has got.
void DrawImprove(StudioModel& model) {
  if (model.improver.Running()) {
    if (ImGui::Button("Stop improving")) model.StopImproving();
  } else if (ImGui::Button("Improve plan")) {
    model.StartImproving();
  }
  if (ImGui::IsItemHovered()) {
    ImGui::SetTooltip("Search for a better plan with the chosen policy in the background (symmetries of the area,\n"
                      "branching from the best plan); the map shows the best plan so far. Any edit stops it.");
  }
  if (!model.improved) return;
  const ImproveProgress& p = model.improved->progress;
  const sim::Outcome& o = model.improved->plan->outcome;
  ImGui::TextColored(kNoticeText, "%s: %d rollouts in %.1f s, %d better plans; J %.5f -> %.5f (%d / %d)",
                     model.improver.Running() ? "improving" : "improved", p.rollouts, p.seconds, p.improvements - 1,
                     p.startCost, o.cost, o.completed, o.tasks);
}

/// The policy list, decoding and the buttons beside them.
void DrawPolicy(StudioModel& model) {
  PolicyList& policies = model.policies;
  std::vector<const char*> labels;
  for (const PolicyList::Entry& e : policies.entries) labels.push_back(e.label.c_str());
  ImGui::SetNextItemWidth(-1);
  if (ImGui::Combo("##policy", &policies.index, labels.data(), static_cast<int>(labels.size()))) {
    policies.followsScenario = false;  // the user's pick stays, whatever is opened next
    model.Replan();
  }
  const PolicyList::Entry* current = policies.current();
  if (ImGui::IsItemHovered() && current) {
    ImGui::SetTooltip("%s", current->network ? current->spec.c_str() : sim::DescribeClassicalPolicy(current->spec).c_str());
  }
  ImGui::BeginDisabled(!(current && current->network));
  if (EnumRadio("greedy", &policies.decode, Decode::kGreedy)) model.Replan();
  ImGui::SameLine();
  if (EnumRadio("best of", &policies.decode, Decode::kBestOf)) model.Replan();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  if (ImGui::InputInt("samples", &policies.bestK)) policies.bestK = std::clamp(policies.bestK, 1, 1024);
  if (ImGui::IsItemDeactivatedAfterEdit() && policies.decode == Decode::kBestOf) model.Replan();
  ImGui::EndDisabled();
  if (ImGui::Button("Weight file...")) model.RequestFile(FilePurpose::kWeights);
  ImGui::SameLine();
  if (ImGui::Button("Re-plan")) model.Replan();
  ImGui::SameLine();
  DrawImprove(model);

  const Plan* raw = model.RawPlan();
  if (raw && !raw->error.empty()) ImGui::TextColored(kErrorText, "%s: %s", raw->policy.c_str(), raw->error.c_str());
  if (raw && !raw->warnings.empty()) {
    ImGui::TextColored(kNoticeText, "Outside this network's training (it may fly badly):");
    for (const std::string& w : raw->warnings) ImGui::TextWrapped("  %s", w.c_str());
  }
  if (model.planner.Busy()) ImGui::TextDisabled("planning with %s...", model.requestPolicy.c_str());
  if (model.pinned) {
    ImGui::TextColored(kNoticeText, "Viewing %s from the comparison", model.pinned->policy.c_str());
    ImGui::SameLine();
    if (ImGui::SmallButton("back")) model.pinned.reset();
  }
}

/// Counts at the playback time and the whole mission's outcome.
void DrawMetrics(const Plan& plan, double timeH) {
  const MissionStateAt now = MissionAt(plan, timeH);
  const int n = plan.problem->NumTasks();
  ImGui::Text("at %s", FormatTime(timeH).c_str());
  ImGui::Text("completed %d / %d (%.1f %%), missed %d, in flight %d", now.completed, n, 100.0 * now.completed / n, now.missed,
              now.assigned);
  ImGui::Text("distance flown %.3f km, decisions %d", now.distanceKm, now.decisions);
  ImGui::Separator();
  const sim::Outcome& o = plan.outcome;
  ImGui::Text("whole mission: %d / %d completed (%.2f %%)", o.completed, o.tasks, 100.0 * o.completed / o.tasks);
  ImGui::Text("cost J = %.5f, distance %.3f km", o.cost, o.distanceKm);
  ImGui::Text("ends at %s", FormatTime(plan.timeline->EndH()).c_str());
  ImGui::TextDisabled("planned in %.1f ms (%.1f us per decision)", plan.planMs, plan.msPerDecision * 1000);
}

/// The tasks missed by the playback time; a click rings one and centres the map on it.
void DrawMissed(StudioModel& model, const Plan& plan, MissionPanel::MissedCache* cache) {
  const double timeH = model.playback.timeH;
  if (cache->plan != plan.timeline) cache->plan = plan.timeline, cache->tasks = MissedTasks(plan);
  // Missed by now: those whose deadline has passed unserved (the cache is in deadline order).
  std::vector<int> now;
  for (int k : cache->tasks) {
    if (plan.timeline->TaskStateAt(k, timeH) == sim::TaskState::kMissed) now.push_back(k);
  }
  if (!ImGui::TreeNodeEx("missed", ImGuiTreeNodeFlags_DefaultOpen, "Missed tasks so far (%zu of %zu)", now.size(),
                         cache->tasks.size())) {
    return;
  }
  if (ImGui::BeginChild("missedlist", ImVec2(0, 90), true)) {
    // Only the rows in sight are laid out (thousands may be missed).
    ImGuiListClipper clipper;
    clipper.Begin(static_cast<int>(now.size()));
    while (clipper.Step()) {
      for (int row = clipper.DisplayStart; row < clipper.DisplayEnd; ++row) {
        const int k = now[row];
        char label[96];
        std::snprintf(label, sizeof label, "task %d  deadline %.3f h", k, plan.problem->DeadlineH(k));
        if (ImGui::Selectable(label, model.mapRequests.highlightTask == k - 1)) {
          model.mapRequests.highlightTask = k - 1;
          model.mapRequests.centerOn = {plan.problem->X(k), plan.problem->Y(k)};
        }
      }
    }
  }
  ImGui::EndChild();
  ImGui::TreePop();
}

}  // namespace

void MissionPanel::Draw(StudioModel& model) {
  ImGui::SetNextWindowPos(ImVec2(10, 30), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, 430), ImGuiCond_FirstUseEver);
  if (model.focus == Focus::kMission) ImGui::SetNextWindowFocus();
  if (!ImGui::Begin("Mission", &model.windows[Window::kMission])) {
    ImGui::End();
    return;
  }
  NoteWindowRect(&model.freeRegion);
  const sim::Scenario& sc = model.doc.scenario();
  ImGui::Text("%s", sc.name.empty() ? "(unnamed scenario)" : sc.name.c_str());
  ImGui::TextDisabled("%d tasks, %d UAVs, %.2f x %.2f km%s", sc.NumTasks(), sc.fleet.robots, sc.widthKm, sc.heightKm,
                      model.doc.dirty() ? ", edited" : "");
  Section("Policy");
  DrawPolicy(model);
  Section("Metrics");
  if (const Plan* plan = model.ShownPlan()) {
    DrawMetrics(*plan, model.playback.timeH);
    DrawMissed(model, *plan, &missed);
  } else {
    ImGui::TextDisabled("no mission planned for this scenario yet");
  }
  ImGui::End();
}

}  // namespace mrta::studio

