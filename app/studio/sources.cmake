# The studio's sources common to every platform (paths relative to app/): the model, the
# panels, the map and chart renderers, the state as JSON, and the shortcut keys (Dear
# ImGui's GLFW backend on the desktop and in Emscripten's GLFW port alike). Each build
# adds its platform's pieces, chosen by source file: the window (platform/), how jobs run
# (live/), the file dialog, and the training tab.
set(MRTA_STUDIO_COMMON_SOURCES
  studio/document.cpp
  studio/improver.cpp
  studio/network_cache.cpp
  studio/planner.cpp
  studio/settings.cpp
  studio/studio.cpp
  studio/studio_json.cpp
  studio/studio_model.cpp
  studio/draw/charts.cpp
  studio/draw/map_view.cpp
  studio/panels/compare.cpp
  studio/panels/dialogs.cpp
  studio/panels/editor.cpp
  studio/panels/map.cpp
  studio/panels/menu.cpp
  studio/panels/mission.cpp
  studio/panels/playback.cpp
  studio/panels/training_history.cpp
  studio/panels/uav_table.cpp
  studio/panels/widgets.cpp
  studio/platform/keys_glfw.cpp)
