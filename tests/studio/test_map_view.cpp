// What the map shows of a live mission (draw/map_view.h), drawn into a headless ImGui
// context: a victim not yet reported is not drawn and cannot be picked, unless the
// "show unreported" toggle draws it faded; a leg cut by a UAV's loss ends where the UAV
// fell.
#include <gtest/gtest.h>
#include <imgui.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "draw/map_view.h"
#include "mrta/sim/generators.h"
#include "planner.h"

namespace mrta::studio {
namespace {

/// An ImGui frame without a window: the font atlas built, a display size set.
class Frame {
 public:
  Frame() {
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(800, 600);
    io.IniFilename = nullptr;
    unsigned char* pixels;
    int w, h;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);
    ImGui::NewFrame();
  }
  ~Frame() {
    ImGui::EndFrame();
    ImGui::DestroyContext();
  }
  ImDrawList* list() { return ImGui::GetForegroundDrawList(); }
};

/// `tasks` victims of the flood generator, `robots` UAVs.
sim::Scenario Flood(int tasks, int robots, uint64_t seed) {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = tasks;
  spec.count = 1;
  spec.seed = seed;
  spec.fleet.robots = robots;
  return sim::Generate(spec)[0];
}

/// A small flood scenario whose task 0 is reported at 1 h.
sim::Scenario LateReport() {
  sim::Scenario sc = Flood(12, 3, 5);
  sc.tasks[0].releaseH = 1.0;
  sc.tasks[0].deadlineH = std::max(sc.tasks[0].deadlineH, 2.0);
  return sc;
}

std::vector<DrawnMarker> TaskMarkers(MapView& view, const MapScene& scene, Frame& frame) {
  std::vector<DrawnMarker> markers, tasks;
  view.Draw(frame.list(), scene, &markers);
  for (const DrawnMarker& m : markers) {
    if (m.kind == "task") tasks.push_back(m);
  }
  return tasks;
}

TEST(MapView, AVictimNotYetReportedIsHiddenOrFadedAndPickedOnlyWhenShown) {
  Frame frame;
  const sim::Scenario sc = LateReport();
  MapView view;
  view.SetCanvas(ImVec2(0, 0), ImVec2(800, 600));
  view.Fit(sc.widthKm, sc.heightKm);
  MapScene scene;
  scene.scenario = &sc;
  scene.timeH = 0.5;
  const ImVec2 at = view.ToScreen(sc.tasks[0].x, sc.tasks[0].y);

  std::vector<DrawnMarker> tasks = TaskMarkers(view, scene, frame);
  EXPECT_EQ(tasks.size(), sc.tasks.size() - 1);
  for (const DrawnMarker& m : tasks) EXPECT_NE(m.index, 0) << "an unreported victim is drawn";
  EXPECT_EQ(view.TaskAt(sc, at, 6, {0.5, false}), -1) << "a hidden victim is picked";

  scene.showUnreported = true;
  tasks = TaskMarkers(view, scene, frame);
  ASSERT_EQ(tasks.size(), sc.tasks.size());
  EXPECT_EQ(tasks[0].index, 0);
  EXPECT_EQ(tasks[0].state, "unreported");
  EXPECT_LT(tasks[0].color >> 24, 255u) << "faded";
  EXPECT_EQ(view.TaskAt(sc, at, 6, {0.5, true}), 0);

  scene.timeH = 1.5;  // reported by then: drawn as any other
  scene.showUnreported = false;
  tasks = TaskMarkers(view, scene, frame);
  ASSERT_EQ(tasks.size(), sc.tasks.size());
  EXPECT_NE(tasks[0].state, "unreported");
  EXPECT_EQ(view.TaskAt(sc, at, 6, {1.5, false}), 0);
}

TEST(MapView, ALegCutByALossEndsWhereTheUavFell) {
  sim::Scenario sc = Flood(40, 4, 2);
  PolicyChoice edf;
  edf.spec = "edf";
  const auto free = FlyPlan(sc, sim::RuleSet::kPaper, edf, 1);
  ASSERT_EQ(free->error, "");
  // Lose UAV 1 half-way through its second leg.
  const std::vector<sim::Leg>& legs = free->timeline->Legs(1);
  ASSERT_GE(legs.size(), 2u);
  const double lossH = 0.5 * (legs[1].departH + legs[1].arriveH);
  sc.losses.push_back({1, lossH});
  const auto cut = FlyPlan(sc, sim::RuleSet::kPaper, edf, 1);
  ASSERT_EQ(cut->error, "");
  const std::vector<sim::Leg>& flown = cut->timeline->Legs(1);
  ASSERT_EQ(flown.size(), 2u);
  EXPECT_EQ(flown[1].cutH, lossH);
  const std::array<double, 2> end = LegEndKm(*cut->timeline, 1, flown[1]);
  const UavState fell = UavStateAt(*cut, 1, lossH + 1.0);
  EXPECT_TRUE(fell.lost);
  EXPECT_NEAR(end[0], fell.x, 1e-9);
  EXPECT_NEAR(end[1], fell.y, 1e-9);
  const sim::Problem& pb = *cut->problem;
  EXPECT_GT(std::hypot(end[0] - pb.X(flown[1].to), end[1] - pb.Y(flown[1].to)), 1e-3) << "drawn to its target";
  // A leg flown to its end ends at its target.
  const std::array<double, 2> whole = LegEndKm(*cut->timeline, 1, flown[0]);
  EXPECT_EQ(whole[0], pb.X(flown[0].to));
  EXPECT_EQ(whole[1], pb.Y(flown[0].to));
}

}  // namespace
}  // namespace mrta::studio
