// The flood map: a view transform (pan, zoom about the cursor, fit), the terrain
// picture under everything, and the drawing of depot, tasks, UAVs and tours.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <imgui.h>

#include "mrta/sim/generators.h"
#include "mrta/sim/scenario.h"
#include "planner.h"

namespace mrta::studio {

/// Colours of the map (RGBA packed as ImGui's IM_COL32).
namespace colors {
/// Deadline colour: the plasma ramp from the earliest (dark violet) to the latest (yellow).
ImU32 Deadline(double deadlineH, double minH, double maxH);
/// A distinct colour per UAV (golden-angle hues, bright enough on land and water).
ImU32 Uav(int robot);
constexpr ImU32 kDepot = IM_COL32(230, 30, 40, 255);
constexpr ImU32 kDepotRim = IM_COL32(255, 255, 255, 255);
constexpr ImU32 kCompleted = IM_COL32(250, 250, 250, 255);
constexpr ImU32 kMissed = IM_COL32(20, 20, 20, 255);
constexpr ImU32 kMissedCross = IM_COL32(255, 40, 40, 255);
constexpr ImU32 kSelection = IM_COL32(0, 230, 255, 255);
}  // namespace colors

/// The terrain picture of an area: land shaded by a noise relief, the river and its
/// flood plain when the scenario came from the flood generator, ponds otherwise.
struct Terrain {
  int width = 0, height = 0;      ///< pixels
  std::vector<uint32_t> rgba;     ///< row 0 = the area's top edge (y = heightKm)
  std::vector<double> riverX, riverY;  ///< river polyline in km (empty if none)
  double plainKm = 0;             ///< the flood plain's half-width (with a river)
};
/// `seed` varies the relief (a hash of the scenario's name, say).
Terrain MakeTerrain(const sim::Scenario& scenario, uint64_t seed, int maxPixels = 512);
/// MakeTerrain in pieces, for jobs that work in slices: BeginTerrain sizes the picture
/// and finds the river (no pixel painted yet), PaintTerrainRows paints rows
/// [first, first + count) of it.
Terrain BeginTerrain(const sim::Scenario& scenario, int maxPixels = 512);
void PaintTerrainRows(const sim::Scenario& scenario, uint64_t seed, int first, int count, Terrain* terrain);

/// What to draw.
struct MapScene {
  const sim::Scenario* scenario = nullptr;  ///< always set: the scenario being edited
  const Plan* plan = nullptr;               ///< the mission flown on it (nullptr if none or stale)
  double timeH = 0.0;
  const std::vector<uint8_t>* selected = nullptr;  ///< per task (index 0..N-1), may be null
  bool depotSelected = false;
  int highlightTask = -1;                   ///< task index (0-based) to ring, -1 none
  int highlightUav = -1;
  /// Every UAV's whole tour; off: each UAV's current leg and a short fading trail, the
  /// whole tour for the highlighted one only.
  bool showTours = false;
  bool showPlanned = true;
  /// Dynamic missions: tasks not yet released at timeH, faded (off: not drawn at all).
  bool showUnreported = false;
};

/// Which tasks the map shows at a time: those released by then, and with showUnreported
/// the others too (faded). What is not shown is not picked either.
struct TaskVisibility {
  double timeH = 0.0;
  bool showUnreported = false;
  bool Visible(const sim::Task& task) const { return showUnreported || task.releaseH <= timeH; }
};

/// Where leg `leg` of `robot` ends (km): its target, or for a leg cut by the robot's
/// loss the point where it fell (sim::Timeline::PositionAt; the map draws nothing beyond).
std::array<double, 2> LegEndKm(const sim::Timeline& timeline, int robot, const sim::Leg& leg);

/// One drawn marker, for tests and the screenshot sidecar: what was drawn where.
struct DrawnMarker {
  std::string kind;   ///< "depot", "task", "uav"
  int index = 0;      ///< task index (0-based) or robot
  float sx = 0, sy = 0;
  ImU32 color = 0;    ///< the fill colour at the marker's centre
  std::string state;  ///< task: pending, assigned, completed, missed
};

class MapView {
 public:
  /// The screen rectangle the map occupies (call every frame before drawing).
  void SetCanvas(ImVec2 origin, ImVec2 size);
  /// The part of the canvas not covered by panels: Fit, the legend and the scale bar use it.
  void SetFrame(ImVec2 min, ImVec2 max) { m_frameMin = min, m_frameMax = max; }
  /// Fits the area [0, w] x [0, h] into the frame with a margin.
  void Fit(double widthKm, double heightKm);
  /// Zooms by `factor` keeping the world point under `screen` fixed.
  void ZoomAbout(ImVec2 screen, float factor);
  void Pan(ImVec2 deltaPx);
  void CenterOn(double xKm, double yKm);

  ImVec2 ToScreen(double xKm, double yKm) const;
  void ToWorld(ImVec2 screen, double* xKm, double* yKm) const;
  double PxPerKm() const { return m_pxPerKm; }
  bool fitted() const { return m_fitted; }

  /// Uploads the terrain picture (replacing the previous one). Needs a GL context
  /// (platform/gl.h: desktop OpenGL or WebGL 2).
  void SetTerrain(const Terrain& terrain);
  /// Draws plain ground until the next SetTerrain.
  void ClearTerrain() { m_hasTerrain = false; }

  /// Draws the scene into `dl`; returns the markers drawn (if `markers` is set).
  void Draw(ImDrawList* dl, const MapScene& scene, std::vector<DrawnMarker>* markers) const;

  /// Task (0-based) nearest to `screen` within `radiusPx` among those `shown`, or -1.
  int TaskAt(const sim::Scenario& scenario, ImVec2 screen, float radiusPx, const TaskVisibility& shown) const;
  bool DepotAt(const sim::Scenario& scenario, ImVec2 screen, float radiusPx) const;
  /// UAV nearest to `screen` within `radiusPx` at time t of `plan`, or -1.
  int UavAt(const Plan& plan, double tH, ImVec2 screen, float radiusPx) const;

  ImVec2 FrameMin() const;
  ImVec2 FrameMax() const;
  /// Marker radius of a task in pixels at the current zoom.
  float TaskRadius() const;

 private:
  ImVec2 m_origin{0, 0}, m_size{1, 1};
  ImVec2 m_frameMin{0, 0}, m_frameMax{0, 0};
  double m_centerX = 0.5, m_centerY = 0.5, m_pxPerKm = 500;
  bool m_fitted = false;
  unsigned m_texture = 0;
  bool m_hasTerrain = false;
  std::vector<double> m_riverX, m_riverY;
};

}  // namespace mrta::studio
