#include "panels/map.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "panels/widgets.h"

namespace mrta::studio {

namespace {

const char* StateLabel(sim::TaskState s) {
  switch (s) {
    case sim::TaskState::kAssigned: return "assigned";
    case sim::TaskState::kCompleted: return "completed";
    case sim::TaskState::kMissed: return "missed";
    default: return "pending";
  }
}

/// Terrain rows painted per slice of its job (a few milliseconds).
constexpr int kTerrainRowsPerSlice = 4;

uint64_t HashString(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace

void MapPanel::UpdateTerrain(const StudioModel& model) {
  // The picture is drawn on a job (a few hundred ms, in bands of rows) and uploaded here,
  // on the GL thread.
  if (std::optional<TerrainResult> done = m_terrainJob.Poll()) {
    m_makingKey.clear();
    if (done->key == m_wantedKey) {
      m_view.SetTerrain(done->terrain);
      m_shownKey = done->key;
    }
  }
  const sim::Scenario& sc = model.doc.scenario();
  char key[160];
  std::snprintf(key, sizeof key, "%s|%g|%g", sc.name.c_str(), sc.widthKm, sc.heightKm);
  if (m_wantedKey != key) m_view.ClearTerrain();  // plain ground until the new picture is ready
  m_wantedKey = key;
  if (m_shownKey == key || !m_makingKey.empty()) return;
  m_makingKey = key;
  // A band of rows per slice (live/job.h): a 512-pixel picture takes a few hundred ms.
  m_terrainJob.Submit([scenario = sc, key = m_makingKey, terrain = std::make_shared<Terrain>(), row = -1](
                          JobOutbox<TerrainResult>& out) mutable {
    if (row < 0) {
      *terrain = BeginTerrain(scenario);
      row = 0;
      return Slice::kMore;
    }
    PaintTerrainRows(scenario, HashString(scenario.name), row, kTerrainRowsPerSlice, terrain.get());
    row += kTerrainRowsPerSlice;
    if (row < terrain->height) return Slice::kMore;
    out.Publish({key, std::move(*terrain)});
    return Slice::kDone;
  });
}

void MapPanel::Draw(StudioModel& model) {
  const ImGuiIO& io = ImGui::GetIO();
  MapRequests& requests = model.mapRequests;
  if (requests.centerOn) m_view.CenterOn((*requests.centerOn)[0], (*requests.centerOn)[1]);
  requests.centerOn.reset();
  const float top = ImGui::GetFrameHeight();
  const ImVec2 canvasMin(0, top), canvasMax(io.DisplaySize.x, io.DisplaySize.y);
  m_view.SetCanvas(canvasMin, ImVec2(canvasMax.x - canvasMin.x, canvasMax.y - canvasMin.y));
  // The part of the map no panel covers: fitting, the legend and the scale bar use it.
  const FreeRegion& free = model.freeRegion;
  const ImVec2 freeMin(std::min(free.left, canvasMax.x - 200), canvasMin.y),
      freeMax(std::max(free.right, freeMin.x + 200), std::max(free.bottom, canvasMin.y + 200));
  m_view.SetFrame(freeMin, freeMax);
  const sim::Scenario& sc = model.doc.scenario();
  if (requests.fit || model.frames <= 3) {
    m_view.Fit(sc.widthKm, sc.heightKm);
    requests.fit = false;
  }
  // A share link's view is relative to the fit: applied over it, again while the first
  // frames fit anew (the windows settle), and the view on screen is published for links.
  const ImVec2 frameCentre((freeMin.x + freeMax.x) / 2, (freeMin.y + freeMax.y) / 2);
  MapView fitted = m_view;
  fitted.Fit(sc.widthKm, sc.heightKm);
  if (requests.view) {
    m_view = fitted;
    m_view.ZoomAbout(frameCentre, static_cast<float>(requests.view->zoom));
    double x, y;
    m_view.ToWorld(frameCentre, &x, &y);
    const double px = m_view.PxPerKm();
    m_view.Pan(ImVec2(static_cast<float>((x - requests.view->centerXKm) * px),
                      static_cast<float>((requests.view->centerYKm - y) * px)));
    if (model.frames > 3) requests.view.reset();
  }
  share::SharedView shown;
  m_view.ToWorld(frameCentre, &shown.centerXKm, &shown.centerYKm);
  shown.zoom = m_view.PxPerKm() / fitted.PxPerKm();
  model.shownView = shown;
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  dl->AddRectFilled(canvasMin, canvasMax, IM_COL32(38, 44, 52, 255));
  MapScene scene;
  scene.scenario = &sc;
  scene.plan = model.ShownPlan();
  scene.timeH = model.playback.timeH;
  if (model.selection.tasks.size() != static_cast<size_t>(sc.NumTasks())) model.selection.tasks.assign(sc.NumTasks(), 0);
  scene.selected = &model.selection.tasks;
  scene.depotSelected = model.selection.depot;
  scene.highlightTask = requests.highlightTask;
  // The UAV whose whole tour is drawn: the hovered one (its table row, or on the map),
  // else the one selected in the table.
  scene.highlightUav = requests.highlightUav >= 0 ? requests.highlightUav
                       : m_hoverUav >= 0          ? m_hoverUav
                                                  : requests.selectedUav;
  if (scene.highlightUav >= sc.fleet.robots) scene.highlightUav = requests.selectedUav = -1;  // another fleet now
  scene.showTours = requests.showTours;
  scene.showPlanned = requests.showPlanned;
  scene.showUnreported = requests.showUnreported;
  m_markers.clear();
  m_view.Draw(dl, scene, model.recordMarkers ? &m_markers : nullptr);  // screenshots, the page's state
  // The drag rectangle of a box selection.
  if (m_drag == Drag::kBox) {
    dl->AddRectFilled(m_dragStart, io.MousePos, IM_COL32(0, 200, 255, 40));
    dl->AddRect(m_dragStart, io.MousePos, IM_COL32(0, 200, 255, 200));
  }
  Input(model, canvasMin, canvasMax);
}

namespace {

/// The tasks the map shows now (and so lets the pointer pick).
TaskVisibility Shown(const StudioModel& model) { return {model.playback.timeH, model.mapRequests.showUnreported}; }

}  // namespace

void MapPanel::Input(StudioModel& model, const ImVec2& canvasMin, const ImVec2& canvasMax) {
  ImGuiIO& io = ImGui::GetIO();
  const ImVec2 mouse = io.MousePos;
  const bool inside = mouse.x >= canvasMin.x && mouse.y >= canvasMin.y && mouse.x < canvasMax.x && mouse.y < canvasMax.y;
  const bool free = inside && !io.WantCaptureMouse && !model.FileDialogActive() && !model.ignoreMouse;
  const sim::Scenario& sc = model.doc.scenario();
  const Plan* plan = model.ShownPlan();
  const float pick = std::max(8.0f, m_view.TaskRadius() + 4);

  m_hoverTask = -1;
  m_hoverUav = -1;
  if (free && m_drag == Drag::kNone) {
    if (plan) m_hoverUav = m_view.UavAt(*plan, model.playback.timeH, mouse, pick + 2);
    if (m_hoverUav < 0) m_hoverTask = m_view.TaskAt(sc, mouse, pick, Shown(model));
  }

  if (free && io.MouseWheel != 0) m_view.ZoomAbout(mouse, std::pow(1.15f, io.MouseWheel));
  // Right or middle drag pans everywhere.
  if (free && (ImGui::IsMouseDragging(ImGuiMouseButton_Right) || ImGui::IsMouseDragging(ImGuiMouseButton_Middle))) {
    m_view.Pan(io.MouseDelta);
  }
  if (free && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) Click(model, mouse, pick);

  std::vector<uint8_t>& selected = model.selection.tasks;
  if (m_drag == Drag::kPan && ImGui::IsMouseDown(ImGuiMouseButton_Left)) m_view.Pan(io.MouseDelta);
  if (m_drag == Drag::kMove && ImGui::IsMouseDown(ImGuiMouseButton_Left) &&
      (io.MouseDelta.x != 0 || io.MouseDelta.y != 0) && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 2.0f)) {
    double wx, wy;
    m_view.ToWorld(mouse, &wx, &wy);
    const double dx = wx - m_dragWorldX, dy = wy - m_dragWorldY;
    sim::Scenario s = model.doc.scenario();
    for (int i = 0; i < s.NumTasks(); ++i) {
      if (selected[i]) s.tasks[i].x += dx, s.tasks[i].y += dy;
    }
    if (model.selection.depot) s.depotX += dx, s.depotY += dy;
    const std::string problem = model.doc.Apply(s, "move", "drag");
    if (problem.empty()) {
      m_dragWorldX = wx, m_dragWorldY = wy;
      model.Replan();
    } else {
      model.Refuse("Refused (move): " + problem);
    }
  }
  if (ImGui::IsMouseReleased(ImGuiMouseButton_Left)) {
    if (m_drag == Drag::kBox) {
      const sim::Scenario& now = model.doc.scenario();
      const float x0 = std::min(m_dragStart.x, mouse.x), x1 = std::max(m_dragStart.x, mouse.x);
      const float y0 = std::min(m_dragStart.y, mouse.y), y1 = std::max(m_dragStart.y, mouse.y);
      const TaskVisibility shown = Shown(model);
      for (int i = 0; i < now.NumTasks(); ++i) {
        if (!shown.Visible(now.tasks[i])) continue;  // what the map does not show is not selected
        const ImVec2 p = m_view.ToScreen(now.tasks[i].x, now.tasks[i].y);
        if (p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1) selected[i] = 1;
      }
    }
    m_drag = Drag::kNone;
    model.doc.EndMerge();
  }
  if (free && m_drag == Drag::kNone) Tooltip(model, mouse);
  if (free) {
    ImGui::SetMouseCursor(model.tool == Tool::kAdd || model.tool == Tool::kWhatIf ? ImGuiMouseCursor_Hand
                          : (m_hoverTask >= 0)       ? ImGuiMouseCursor_ResizeAll
                                                     : ImGuiMouseCursor_Arrow);
  }
}

void MapPanel::Click(StudioModel& model, const ImVec2& mouse, float pickPx) {
  const ImGuiIO& io = ImGui::GetIO();
  const sim::Scenario& sc = model.doc.scenario();
  std::vector<uint8_t>& selected = model.selection.tasks;
  const int task = m_view.TaskAt(sc, mouse, pickPx, Shown(model));
  const bool depot = task < 0 && m_view.DepotAt(sc, mouse, pickPx);
  double wx, wy;
  m_view.ToWorld(mouse, &wx, &wy);
  m_dragStart = mouse;
  m_dragWorldX = wx, m_dragWorldY = wy;
  model.mapRequests.highlightTask = -1;
  if (model.tool == Tool::kWhatIf) {
    if (m_hoverUav >= 0) {
      model.LoseUavNow(m_hoverUav);
    } else if (task < 0 && !depot) {
      model.ReportVictimNow(wx, wy);
    }
    m_hoverTask = m_hoverUav = -1;
  } else if (model.tool == Tool::kAdd && task < 0 && !depot) {
    sim::Scenario s = sc;
    s.tasks.push_back({wx, wy, model.newTaskDeadlineH});
    model.Edit(s, "add a task");
    m_hoverTask = m_hoverUav = -1;
    selected.assign(model.doc.scenario().NumTasks(), 0);
    if (model.doc.scenario().NumTasks() == s.NumTasks()) selected.back() = 1;
  } else if (model.tool == Tool::kDelete && task >= 0) {
    sim::Scenario s = sc;
    s.tasks.erase(s.tasks.begin() + task);
    model.Edit(s, "delete a task");
    m_hoverTask = m_hoverUav = -1;
    selected.assign(model.doc.scenario().NumTasks(), 0);
  } else if (task >= 0 || depot) {
    if (io.KeyCtrl && task >= 0) {
      selected[task] ^= 1;
    } else if (io.KeyCtrl && depot) {
      model.selection.depot = !model.selection.depot;
    } else if (depot) {
      if (!io.KeyShift) std::fill(selected.begin(), selected.end(), 0);
      model.selection.depot = true;
    } else {
      if (!selected[task] && !io.KeyShift) {
        std::fill(selected.begin(), selected.end(), 0);
        model.selection.depot = false;
      }
      selected[task] = 1;
    }
    m_drag = Drag::kMove;
  } else if (io.KeyShift || io.KeyCtrl) {
    m_drag = Drag::kBox;
  } else {
    std::fill(selected.begin(), selected.end(), 0);
    model.selection.depot = false;
    m_drag = Drag::kPan;
  }
}

void MapPanel::Tooltip(const StudioModel& model, const ImVec2& mouse) const {
  const sim::Scenario& sc = model.doc.scenario();
  const Plan* plan = model.ShownPlan();
  const double timeH = model.playback.timeH;
  if (m_hoverUav >= 0 && plan) {
    const UavState u = UavStateAt(*plan, m_hoverUav, timeH);
    const sim::Fleet& f = plan->problem->scenario().fleet;
    ImGui::BeginTooltip();
    ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(colors::Uav(m_hoverUav)), "UAV %d", m_hoverUav);
    ImGui::Text("range left  %.3f / %.3f km", u.rangeLeftKm, f.rangeKm);
    ImGui::Text("payload     %d / %d kits", u.payloadLeft, f.capacity);
    if (u.target > 0) ImGui::Text("%s task %d", u.flying ? "flying to" : "at", u.target);
    else if (u.target == 0) ImGui::Text("%s the depot", u.flying ? "flying to" : "at");
    ImGui::Text("tours %d, kits delivered %d, flown %.3f km", u.tours, u.delivered, u.distanceKm);
    const double lostAt = plan->timeline->LostAtH(m_hoverUav);
    if (u.lost) {
      ImGui::TextColored(kErrorText, "lost at %s", FormatTime(lostAt).c_str());
    } else if (model.tool == Tool::kWhatIf) {
      ImGui::TextDisabled("click: lost now");
    }
    ImGui::EndTooltip();
    return;
  }
  if (m_hoverTask >= 0 && m_hoverTask < sc.NumTasks()) {
    const sim::Task& t = sc.tasks[m_hoverTask];
    ImGui::BeginTooltip();
    ImGui::Text("Task %d", m_hoverTask + 1);
    ImGui::Text("position  (%.3f, %.3f) km", t.x, t.y);
    ImGui::Text("deadline  %s", FormatTime(t.deadlineH).c_str());
    if (plan) {
      const sim::TaskState s = plan->timeline->TaskStateAt(m_hoverTask + 1, timeH);
      ImGui::Text("state     %s", StateLabel(s));
      const int robot = plan->timeline->TaskRobot(m_hoverTask + 1);
      if (robot >= 0) {
        ImGui::Text("UAV       %d", robot);
        ImGui::Text("%s   %s", s == sim::TaskState::kCompleted ? "completed" : "arrival  ",
                    FormatTime(plan->timeline->TaskArrivalH(m_hoverTask + 1)).c_str());
      }
    }
    ImGui::EndTooltip();
    return;
  }
  if (m_view.DepotAt(sc, mouse, 10)) {
    ImGui::SetTooltip("Depot (%.3f, %.3f) km\n%d UAVs, range %.2f km, %d kits, %.1f km/h", sc.depotX, sc.depotY,
                      sc.fleet.robots, sc.fleet.rangeKm, sc.fleet.capacity, sc.fleet.speedKmh);
  }
}

}  // namespace mrta::studio
