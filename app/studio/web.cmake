# The studio as a web page (included by app/CMakeLists.txt under Emscripten): the same
# sources as the desktop's, with the web's pieces chosen by source file: the window
# (platform_emscripten.cpp: Emscripten's GLFW port, WebGL 2), jobs run inside each frame
# (live/job_frames.cpp: no threads, so no SharedArrayBuffer and no COOP/COEP headers:
# any static host serves it), the browser's file picker (file_dialog_web.cpp) and a
# training tab that reads a run's metrics (training_viewer.cpp). Dear ImGui comes from
# the 1.86 sources that `apt-get source imgui` unpacks (scripts/setup.sh).
set(MRTA_IMGUI_SOURCE_DIR "/usr/local/src/mrta-imgui/imgui-1.86+ds" CACHE PATH
    "Dear ImGui 1.86 sources for the web build (apt-get source imgui; scripts/setup.sh)")
set(MRTA_WEB_SITE_DIR "${CMAKE_BINARY_DIR}/site" CACHE PATH "Where the web studio's site is assembled")
if(NOT EXISTS "${MRTA_IMGUI_SOURCE_DIR}/imgui.cpp")
  message(WARNING "No Dear ImGui sources in ${MRTA_IMGUI_SOURCE_DIR} (run scripts/setup.sh): no web studio")
  return()
endif()

set(imgui ${MRTA_IMGUI_SOURCE_DIR})
add_library(mrta_imgui_web STATIC
  ${imgui}/imgui.cpp ${imgui}/imgui_draw.cpp ${imgui}/imgui_tables.cpp ${imgui}/imgui_widgets.cpp
  ${imgui}/backends/imgui_impl_glfw.cpp ${imgui}/backends/imgui_impl_opengl3.cpp)
target_include_directories(mrta_imgui_web PUBLIC ${imgui} ${imgui}/backends)
# WebGL 2 is OpenGL ES 3 ("#version 300 es"); the backend would assume ES 2 here.
target_compile_definitions(mrta_imgui_web PUBLIC IMGUI_IMPL_OPENGL_ES3)
target_compile_options(mrta_imgui_web PRIVATE -w)
target_link_options(mrta_imgui_web INTERFACE -sUSE_GLFW=3 -sUSE_WEBGL2=1 -sFULL_ES3=1)
# No reading back of GL state each frame: a synchronous round trip in a browser.
set_source_files_properties(${imgui}/backends/imgui_impl_opengl3.cpp PROPERTIES
  COMPILE_OPTIONS "-include;${CMAKE_CURRENT_SOURCE_DIR}/studio/platform/gl_state_web.h")

include(${CMAKE_CURRENT_LIST_DIR}/sources.cmake)
add_executable(mrta-studio-web
  ${MRTA_STUDIO_COMMON_SOURCES}
  studio/export_demo_web.cpp
  studio/file_dialog_web.cpp
  studio/live/job_frames.cpp
  studio/panels/training_viewer.cpp
  studio/platform/platform_emscripten.cpp
  studio/platform/platform_glfw_gl.cpp
  studio/main_web.cpp)
target_include_directories(mrta-studio-web PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/studio ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrta-studio-web PRIVATE mrta::sim mrta::eval mrta::io mrta::infer mrta::train_metrics mrta::share
                      mrta_imgui_web nlohmann_json::nlohmann_json)
# -o mrta-studio.js: Debian's html minifier crashes on -o page.html; web/site/index.html
# is the page. The runtime stays alive after main() returns (the browser drives frames).
set_target_properties(mrta-studio-web PROPERTIES OUTPUT_NAME mrta-studio SUFFIX ".js"
                      RUNTIME_OUTPUT_DIRECTORY ${MRTA_WEB_SITE_DIR})
target_link_options(mrta-studio-web PRIVATE
  -sENVIRONMENT=web -sALLOW_MEMORY_GROWTH=1 -sFORCE_FILESYSTEM=1
  "-sEXPORTED_RUNTIME_METHODS=['ccall','UTF8ToString','FS','addRunDependency','removeRunDependency']")

# The rest of the site: the page, the shipped policies (fetched from the same origin) and
# the desktop's font, copied on every build.
set(site_sources ${PROJECT_SOURCE_DIR}/web/site/index.html ${PROJECT_SOURCE_DIR}/web/site/mrta-page.js)
file(GLOB shipped_policies ${PROJECT_SOURCE_DIR}/assets/policies/*.bin)
set(font /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf)
set(policy_names "")
foreach(p ${shipped_policies})
  get_filename_component(name ${p} NAME)
  list(APPEND policy_names "\"${name}\"")
endforeach()
list(JOIN policy_names "," policy_list)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/policies.json "[${policy_list}]\n")
add_custom_target(mrta-studio-site ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MRTA_WEB_SITE_DIR}/policies ${MRTA_WEB_SITE_DIR}/fonts
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${site_sources} ${MRTA_WEB_SITE_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${shipped_policies} ${CMAKE_CURRENT_BINARY_DIR}/policies.json
          ${MRTA_WEB_SITE_DIR}/policies
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${font} ${MRTA_WEB_SITE_DIR}/fonts
  DEPENDS ${site_sources} ${shipped_policies}
  COMMENT "Assembling the web studio's site in ${MRTA_WEB_SITE_DIR}")
add_dependencies(mrta-studio-site mrta-studio-web)
