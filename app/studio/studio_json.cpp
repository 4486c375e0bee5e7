#include "studio_json.h"

#include <imgui.h>
#include <nlohmann/json.hpp>

#include "studio.h"

namespace mrta::studio {

std::string SidecarJson(const Studio& studio) {
  const StudioModel& model = studio.model();
  const MapView& view = studio.map().view();
  nlohmann::json j;
  const ImGuiIO& io = ImGui::GetIO();
  j["display"] = {io.DisplaySize.x, io.DisplaySize.y};
  j["time_h"] = model.playback.timeH;
  j["scenario"] = model.doc.scenario().name;
  j["tasks"] = model.doc.scenario().NumTasks();
  j["area"] = {model.doc.scenario().widthKm, model.doc.scenario().heightKm};  // km
  double ox, oy;
  view.ToWorld(ImVec2(0, 0), &ox, &oy);
  j["view"] = {{"px_per_km", view.PxPerKm()}, {"x_at_left", ox}, {"y_at_top", oy}};
  j["frame"] = {view.FrameMin().x, view.FrameMin().y, view.FrameMax().x, view.FrameMax().y};
  j["error"] = model.errorPopup;
  j["message"] = model.message;
  if (const Plan* raw = model.RawPlan(); raw && !raw->error.empty()) j["plan_error"] = raw->error;
  if (const Plan* raw = model.RawPlan(); raw && !raw->warnings.empty()) j["plan_warnings"] = raw->warnings;
  if (const Plan* p = model.ShownPlan()) {
    j["plan"] = {{"policy", p->policy}, {"completed", p->outcome.completed}, {"cost", p->outcome.cost},
                 {"end_h", p->timeline->EndH()}, {"decisions_before", MissionAt(*p, model.playback.timeH).decisions}};
  }
  nlohmann::json markers = nlohmann::json::array();
  for (const DrawnMarker& m : studio.map().markers()) {
    const ImU32 c = m.color;
    markers.push_back({{"kind", m.kind}, {"index", m.index}, {"x", m.sx}, {"y", m.sy},
                       {"rgb", {c & 255, (c >> 8) & 255, (c >> 16) & 255}}, {"state", m.state}});
  }
  j["markers"] = markers;
  // Names, paths and messages need not be UTF-8 (a path's bytes): U+FFFD for each bad byte.
  return j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string StateJson(const Studio& studio) {
  const StudioModel& model = studio.model();
  const sim::Scenario& sc = model.doc.scenario();
  nlohmann::json j;
  j["scenario"] = sc.name;
  j["tasks"] = sc.NumTasks();
  j["robots"] = sc.fleet.robots;
  j["time"] = model.playback.timeH;
  j["frame"] = model.frames;
  j["playing"] = model.playback.playing;
  j["planning"] = model.planner.Busy();
  j["comparing"] = studio.Comparing();
  j["revision"] = model.doc.revision();
  j["error"] = model.errorPopup;
  j["message"] = model.message;
  nlohmann::json decisions = nlohmann::json::array();
  if (const Plan* p = model.ShownPlan()) {
    j["policy"] = p->policy;
    j["completed"] = p->outcome.completed;
    j["cost"] = p->outcome.cost;
    j["distance"] = p->outcome.distanceKm;
    j["plan_ms"] = p->planMs;
    j["plan_request"] = p->request;
    j["plan_current"] = p->request == model.requestId;
    j["end_h"] = p->timeline->EndH();
    nlohmann::json times = nlohmann::json::array();  // hours, one per decision
    for (const sim::Decision& d : p->timeline->Decisions()) {
      decisions.push_back({d.robot, d.node});
      times.push_back(d.timeH);
    }
    j["decision_times"] = std::move(times);
    const MissionStateAt at = MissionAt(*p, model.playback.timeH);
    j["at"] = {{"completed", at.completed}, {"missed", at.missed}, {"assigned", at.assigned},
               {"pending", at.pending}, {"distance", at.distanceKm}, {"decisions", at.decisions}};
  } else {
    j["policy"] = "";
    j["completed"] = 0;
    j["cost"] = nullptr;
    j["distance"] = 0;
    j["plan_current"] = false;
  }
  // The newest request, and the one a failed plan answered: a script waiting for its
  // request's plan tells an error of an earlier request (shown until the new plan is
  // taken in, a frame after the planner turns idle) from its own.
  j["request"] = model.requestId;
  if (const Plan* raw = model.RawPlan(); raw && !raw->error.empty()) {
    j["plan_error"] = raw->error;
    j["plan_error_request"] = raw->request;
  }
  if (const std::optional<ImprovedPlan>& im = model.improved) {
    j["improve"] = {{"running", model.improver.Running()}, {"rollouts", im->progress.rollouts},
                    {"improvements", im->progress.improvements}, {"start_cost", im->progress.startCost}};
  }
  const TrainingHistory& h = studio.training().history();
  j["training"] = {{"steps", h.lastStep + 1}, {"epochs", h.epochs}, {"following", studio.training().following()}};
  if (const Plan* raw = model.RawPlan(); raw && !raw->warnings.empty()) j["plan_warnings"] = raw->warnings;
  j["decisions"] = decisions;
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace mrta::studio
