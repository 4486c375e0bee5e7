#include "panels/editor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <imgui.h>

#include "mrta/sim/generators.h"
#include "panels/widgets.h"

namespace mrta::studio {

namespace {

/// Fleet and area fields; an edit is applied when a field is left.
void DrawFleetAndArea(StudioModel& model) {
  const sim::Scenario& sc = model.doc.scenario();
  sim::Scenario s = sc;
  bool changed = false;
  ImGui::SetNextItemWidth(110);
  ImGui::InputInt("UAVs", &s.fleet.robots);
  changed |= ImGui::IsItemDeactivatedAfterEdit();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(110);
  ImGui::InputInt("kits", &s.fleet.capacity);
  changed |= ImGui::IsItemDeactivatedAfterEdit();
  ImGui::SetNextItemWidth(110);
  ImGui::InputDouble("range km", &s.fleet.rangeKm, 0, 0, "%.3f");
  changed |= ImGui::IsItemDeactivatedAfterEdit();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(110);
  ImGui::InputDouble("km/h", &s.fleet.speedKmh, 0, 0, "%.2f");
  changed |= ImGui::IsItemDeactivatedAfterEdit();
  ImGui::SetNextItemWidth(110);
  ImGui::InputDouble("width km", &s.widthKm, 0, 0, "%.3f");
  changed |= ImGui::IsItemDeactivatedAfterEdit();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(110);
  ImGui::InputDouble("height km", &s.heightKm, 0, 0, "%.3f");
  changed |= ImGui::IsItemDeactivatedAfterEdit();
  if (changed) {
    const bool area = s.widthKm != sc.widthKm || s.heightKm != sc.heightKm;
    model.Edit(s, "fleet / area");
    if (area) model.mapRequests.fit = true;
  }
}

}  // namespace

void EditorPanel::Draw(StudioModel& model) {
  ImGui::SetNextWindowPos(ImVec2(10, 470), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(360, std::max(300.0f, ImGui::GetIO().DisplaySize.y - 480)), ImGuiCond_FirstUseEver);
  if (model.focus == Focus::kEditor) ImGui::SetNextWindowFocus();
  if (!ImGui::Begin("Editor", &model.windows[Window::kEditor])) {
    ImGui::End();
    return;
  }
  NoteWindowRect(&model.freeRegion);
  // Tools.
  EnumRadio("select / move (V)", &model.tool, Tool::kSelect);
  ImGui::SameLine();
  EnumRadio("add (A)", &model.tool, Tool::kAdd);
  ImGui::SameLine();
  EnumRadio("delete (D)", &model.tool, Tool::kDelete);
  EnumRadio("what-if (R)", &model.tool, Tool::kWhatIf);
  ImGui::SameLine();
  ImGui::TextDisabled("at %s: click the map: a victim reported now; a UAV: lost now",
                      FormatTime(model.playback.timeH).c_str());
  ImGui::SetNextItemWidth(120);
  ImGui::DragFloat(model.tool == Tool::kWhatIf ? "new victim's deadline (h after now)" : "new task deadline (h)",
                   &model.newTaskDeadlineH, 0.005f, 0.01f, 10.0f, "%.3f");
  ImGui::BeginDisabled(!model.doc.CanUndo());
  if (ImGui::Button("Undo")) model.UndoRedo(History::kUndo);
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!model.doc.CanRedo());
  if (ImGui::Button("Redo")) model.UndoRedo(History::kRedo);
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::TextDisabled("click: select, shift/ctrl-drag: box, drag: move");

  if (!model.message.empty() && model.nowS - model.messageAtS < 8) {
    ImGui::TextColored(model.messageIsError ? kErrorText : ImVec4(0.6f, 0.9f, 0.6f, 1), "%s", model.message.c_str());
  }

  Section("Selection");
  DrawSelection(model);
  Section("Fleet and area");
  DrawFleetAndArea(model);
  Section("Generate");
  DrawGenerate(model);
  Section("File");
  DrawFile(model);
  ImGui::End();
}

void EditorPanel::DrawSelection(StudioModel& model) {
  const sim::Scenario& sc = model.doc.scenario();
  const std::vector<uint8_t>& selected = model.selection.tasks;
  int count = 0, first = -1;
  for (int i = 0; i < sc.NumTasks(); ++i) {
    if (selected[i]) {
      if (first < 0) first = i;
      ++count;
    }
  }
  if (count == 1) {
    sim::Scenario s = sc;
    sim::Task& t = s.tasks[first];
    ImGui::Text("task %d", first + 1);
    double v[2] = {t.x, t.y};
    ImGui::SetNextItemWidth(200);
    if (ImGui::DragScalarN("x, y (km)", ImGuiDataType_Double, v, 2, 0.001f)) {
      t.x = v[0], t.y = v[1];
      model.Edit(s, "move task " + std::to_string(first + 1), "field-xy-" + std::to_string(first));
    }
    double d = t.deadlineH;
    const double lo = 0.0;
    ImGui::SetNextItemWidth(200);
    if (ImGui::DragScalar("deadline (h)", ImGuiDataType_Double, &d, 0.002f, &lo, nullptr, "%.4f")) {
      t.deadlineH = d;
      model.Edit(s, "deadline of task " + std::to_string(first + 1), "field-dl-" + std::to_string(first));
    }
    if (ImGui::IsItemDeactivated()) model.doc.EndMerge();
  } else if (count > 1) {
    ImGui::Text("%d tasks selected", count);
    ImGui::SetNextItemWidth(120);
    ImGui::DragFloat("##dl", &m_commonDeadlineH, 0.005f, 0.0f, 10.0f, "%.3f h");
    ImGui::SameLine();
    if (ImGui::Button("set deadline of all")) {
      sim::Scenario s = sc;
      for (int i = 0; i < s.NumTasks(); ++i) {
        if (selected[i]) s.tasks[i].deadlineH = m_commonDeadlineH;
      }
      model.Edit(s, "deadline of " + std::to_string(count) + " tasks");
    }
  } else if (model.selection.depot) {
    sim::Scenario s = sc;
    double v[2] = {s.depotX, s.depotY};
    ImGui::SetNextItemWidth(200);
    if (ImGui::DragScalarN("depot x, y (km)", ImGuiDataType_Double, v, 2, 0.001f)) {
      s.depotX = v[0], s.depotY = v[1];
      model.Edit(s, "move the depot", "field-depot");
    }
  } else {
    ImGui::TextDisabled("nothing selected");
  }
  if (count > 0 && ImGui::Button("Delete selected (Del)")) model.DeleteSelected();
}

void EditorPanel::DrawGenerate(StudioModel& model) {
  ImGui::SetNextItemWidth(100);
  EnumCombo("generator", &m_generator, "paper\0authors\0flood\0");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  ImGui::InputInt("seed", &m_genSeed);
  ImGui::SetNextItemWidth(100);
  ImGui::InputInt("tasks", &m_genTasks);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  ImGui::InputInt("UAVs##gen", &m_genRobots);
  ImGui::SetNextItemWidth(100);
  ImGui::InputInt("scenarios", &m_genCount);
  ImGui::BeginDisabled(m_generator == Generator::kAuthors);
  ImGui::SetNextItemWidth(100);
  ImGui::SliderFloat("known at t = 0", &m_genKnownPct, 0.0f, 100.0f, "%.0f %%", ImGuiSliderFlags_AlwaysClamp);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("the others are reported during the mission (a live mission)");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  ImGui::InputFloat("UAVs lost", &m_genLosses, 0.5f, 1.0f, "%.1f");
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("UAVs lost per mission, on average");
  ImGui::EndDisabled();
  if (!ImGui::Button("Generate")) return;
  try {
    sim::GeneratorSpec spec;
    spec.generator = m_generator == Generator::kPaper ? "paper" : m_generator == Generator::kAuthors ? "authors" : "flood";
    spec.tasks = m_genTasks;
    spec.count = std::clamp(m_genCount, 1, 10000);
    spec.seed = static_cast<uint64_t>(m_genSeed);
    if (m_generator != Generator::kAuthors) {
      // Whole percents and tenths of a UAV, as scenario names and share links carry them.
      spec.dynamic.knownShare = std::round(m_genKnownPct) / 100.0;
      spec.dynamic.lossesPerMission = std::round(m_genLosses * 10.0) / 10.0;
    }
    spec.fleet = model.doc.scenario().fleet;
    spec.fleet.robots = m_genRobots;
    if (m_genTasks < 1 || m_genTasks > sim::kMaxTasks) {
      throw std::invalid_argument("tasks: must be in 1.." + std::to_string(sim::kMaxTasks));
    }
    if (m_genRobots < 1 || m_genRobots > 10000) throw std::invalid_argument("UAVs: must be in 1..10000");
    model.doc.Load(sim::Generate(spec), 0, "");
    model.ScenarioOpened();
    model.mapRequests.fit = true;
    model.playback.timeH = 0;
    model.playback.playing = true;
    model.Replan();
  } catch (const std::exception& e) {
    model.Refuse(std::string("Generate: ") + e.what());
  }
}

void EditorPanel::DrawFile(StudioModel& model) {
  Document& doc = model.doc;
  ImGui::TextDisabled("%s%s", doc.path().empty() ? "(not saved)" : doc.path().c_str(), doc.dirty() ? " *" : "");
  if (ImGui::Button("Open...")) model.RequestFile(FilePurpose::kOpen);
  ImGui::SameLine();
  ImGui::BeginDisabled(doc.path().empty());
  if (ImGui::Button("Save")) model.SaveFile(doc.path());
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (ImGui::Button("Save as...")) model.RequestFile(FilePurpose::kSaveAs);
  const int size = static_cast<int>(doc.dataset().size());
  if (size <= 1) return;
  // The scenario opens when the slider is released (each switch rebuilds the terrain).
  if (!m_datasetSliding) m_datasetPick = doc.index();
  ImGui::SetNextItemWidth(200);
  ImGui::SliderInt("scenario of dataset", &m_datasetPick, 0, size - 1);
  m_datasetSliding = ImGui::IsItemActive();
  if (ImGui::IsItemDeactivated() && m_datasetPick != doc.index()) {
    doc.SelectScenario(m_datasetPick);
    model.ScenarioReplaced();  // not ScenarioOpened: an entry may hold what-if edits
    model.playback.timeH = 0;
    model.Replan();
  }
}

}  // namespace mrta::studio
