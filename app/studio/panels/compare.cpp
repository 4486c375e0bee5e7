#include "panels/compare.h"

#include <algorithm>
#include <string>

#include <imgui.h>

#include "panels/widgets.h"

namespace mrta::studio {

namespace {

/// The table's sort key of column `col` (failed rows last).
double SortKey(const Plan& p, int col) {
  if (!p.error.empty()) return 1e300;
  switch (col) {
    case 1: return p.outcome.cost;
    case 2: return -static_cast<double>(p.outcome.completed);
    case 3: return p.outcome.distanceKm;
    case 4: return p.msPerDecision;
    case 5: return p.planMs;
    default: return 0;
  }
}

}  // namespace

void ComparePanel::Start(const StudioModel& model) {
  if (m_job.Busy()) return;
  std::vector<PolicyChoice> choices;
  for (const PolicyList::Entry& e : model.policies.entries) {
    PolicyChoice c;
    c.spec = e.spec;
    c.label = e.label;
    choices.push_back(c);
    if (e.network && m_withBestOf) {
      const int k = model.policies.bestK;
      c.spec += ",best=" + std::to_string(k);
      c.label += " best-of-" + std::to_string(k);
      choices.push_back(c);
    }
  }
  if (model.training.snapshot) {
    PolicyChoice c;
    c.network = model.training.snapshot;
    c.spec.clear();
    c.label = "training snapshot";
    choices.push_back(c);
  }
  m_job.Poll();  // the last comparison's rows, if not taken yet
  m_rows.clear();
  m_total = static_cast<int>(choices.size());
  m_revision = model.doc.revision();
  // One slice flies a few milliseconds of the current row's mission (live/job.h).
  m_job.Submit([choices, scenario = model.doc.scenario(), rows = Rows(),
                flight = std::shared_ptr<Flight>()](JobOutbox<Rows>& out) mutable {
    if (rows.size() < choices.size()) {
      if (!flight) flight = std::make_shared<Flight>(scenario, sim::RuleSet::kPaper, choices[rows.size()], 1);
      if (flight->Advance(kFlightSliceMs)) {
        rows.push_back(flight->Result());
        flight.reset();
        out.Publish(rows);
      }
    }
    return rows.size() < choices.size() ? Slice::kMore : Slice::kDone;
  });
}

void ComparePanel::Draw(StudioModel& model) {
  if (std::optional<Rows> rows = m_job.Poll()) m_rows = std::move(*rows);
  const bool comparing = m_job.Busy();
  ImGui::BeginDisabled(comparing);
  if (ImGui::Button("Run every policy on this scenario")) Start(model);
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::Checkbox("with best-of-K", &m_withBestOf);
  if (comparing) {
    ImGui::SameLine();
    ImGui::ProgressBar(m_total ? static_cast<float>(m_rows.size()) / m_total : 0, ImVec2(-1, 0));
  }
  if (m_rows.empty()) {
    ImGui::TextWrapped("Runs CAM, AM, the pooled CAM and every classical policy on the scenario on the map; "
                       "\"view\" shows a row's mission on the map.");
    return;
  }
  const bool current = m_revision == model.doc.revision();
  if (!current) ImGui::TextColored(kNoticeText, "The scenario changed since: run again to compare the edited one.");
  const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_Sortable | ImGuiTableFlags_BordersInnerV |
                                ImGuiTableFlags_ScrollY | ImGuiTableFlags_ScrollX | ImGuiTableFlags_Resizable;
  if (!ImGui::BeginTable("compare", 7, flags)) return;
  ImGui::TableSetupScrollFreeze(1, 1);
  ImGui::TableSetupColumn("policy", ImGuiTableColumnFlags_WidthFixed, 190);
  ImGui::TableSetupColumn("cost J", ImGuiTableColumnFlags_DefaultSort | ImGuiTableColumnFlags_WidthFixed, 70);
  ImGui::TableSetupColumn("completed", ImGuiTableColumnFlags_WidthFixed, 80);
  ImGui::TableSetupColumn("distance", ImGuiTableColumnFlags_WidthFixed, 65);
  ImGui::TableSetupColumn("us/dec", ImGuiTableColumnFlags_WidthFixed, 55);
  ImGui::TableSetupColumn("plan ms", ImGuiTableColumnFlags_WidthFixed, 60);
  ImGui::TableSetupColumn("", ImGuiTableColumnFlags_NoSort | ImGuiTableColumnFlags_WidthFixed, 40);
  ImGui::TableHeadersRow();
  Rows rows = m_rows;
  if (ImGuiTableSortSpecs* specs = ImGui::TableGetSortSpecs(); specs && specs->SpecsCount > 0) {
    const int col = specs->Specs[0].ColumnIndex;
    const bool asc = specs->Specs[0].SortDirection == ImGuiSortDirection_Ascending;
    std::stable_sort(rows.begin(), rows.end(), [&](const auto& a, const auto& b) {
      if (col == 0) return asc ? a->policy < b->policy : a->policy > b->policy;
      return asc ? SortKey(*a, col) < SortKey(*b, col) : SortKey(*a, col) > SortKey(*b, col);
    });
  }
  for (size_t i = 0; i < rows.size(); ++i) {
    const Plan& p = *rows[i];
    ImGui::TableNextRow();
    ImGui::PushID(static_cast<int>(i));
    ImGui::TableNextColumn();
    const bool shown = model.pinned.get() == &p;
    ImGui::TextColored(shown ? ImVec4(1, 0.85f, 0.3f, 1) : ImGui::GetStyleColorVec4(ImGuiCol_Text), "%s", p.policy.c_str());
    if (!p.error.empty()) {
      ImGui::TableNextColumn();
      ImGui::TextColored(kErrorText, "failed");
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", p.error.c_str());
      ImGui::PopID();
      continue;
    }
    ImGui::TableNextColumn();
    ImGui::Text("%.4f", p.outcome.cost);
    ImGui::TableNextColumn();
    ImGui::Text("%d/%d", p.outcome.completed, p.outcome.tasks);
    ImGui::TableNextColumn();
    ImGui::Text("%.2f", p.outcome.distanceKm);
    ImGui::TableNextColumn();
    ImGui::Text("%.1f", p.msPerDecision * 1000);
    ImGui::TableNextColumn();
    ImGui::Text("%.1f", p.planMs);
    ImGui::TableNextColumn();
    if (current && ImGui::SmallButton("view")) model.pinned = rows[i];
    ImGui::PopID();
  }
  ImGui::EndTable();
}

}  // namespace mrta::studio
