// The map under every window: the terrain picture (made on a job, uploaded here), the
// scenario and the shown mission at the playback time, and the mouse on it: zoom, pan,
// hover tooltips, and the editor's tools (select, box-select, move, add, delete).
#pragma once

#include <string>
#include <vector>

#include <imgui.h>

#include "draw/map_view.h"
#include "live/job.h"
#include "studio_model.h"

namespace mrta::studio {

class MapPanel {
 public:
  /// Takes a finished terrain picture and asks for a new one when the area changed
  /// (call at the start of the frame: the upload needs the GL context).
  void UpdateTerrain(const StudioModel& model);
  /// The terrain of the current scenario is on screen.
  bool TerrainReady() const { return m_shownKey == m_wantedKey; }
  /// Draws the map behind the windows and handles the mouse on it (after the windows,
  /// which have noted the free region).
  void Draw(StudioModel& model);

  const MapView& view() const { return m_view; }
  /// The markers drawn this frame (recorded only when the model's recordMarkers is set).
  const std::vector<DrawnMarker>& markers() const { return m_markers; }

 private:
  enum class Drag { kNone, kPan, kMove, kBox };
  struct TerrainResult {
    std::string key;
    Terrain terrain;
  };

  void Input(StudioModel& model, const ImVec2& canvasMin, const ImVec2& canvasMax);
  void Click(StudioModel& model, const ImVec2& mouse, float pickPx);
  void Tooltip(const StudioModel& model, const ImVec2& mouse) const;

  MapView m_view;
  std::vector<DrawnMarker> m_markers;
  int m_hoverTask = -1, m_hoverUav = -1;
  Drag m_drag = Drag::kNone;
  ImVec2 m_dragStart{0, 0};
  double m_dragWorldX = 0, m_dragWorldY = 0;  // km under the pointer at the last move
  // Terrain, by key name|width|height: on screen, wanted, being made.
  std::string m_shownKey, m_wantedKey, m_makingKey;
  Job<TerrainResult> m_terrainJob;  // declared last: stops before the rest goes
};

}  // namespace mrta::studio
