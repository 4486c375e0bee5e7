# Share links (docs/share-links.md): standard C++ on mrta::sim and mrta::infer (whose one
# policy-spec parser it uses), so the web page's em++ build links the same encoder and
# decoder as mrta and the desktop studio.
add_library(mrta_share STATIC share/share_link.cpp share/share_bytes.cpp share/share_policy.cpp)
add_library(mrta::share ALIAS mrta_share)
target_include_directories(mrta_share PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrta_share PUBLIC mrta::sim mrta::infer)

# The web build has the share links and the studio only (web/CMakeLists.txt adds this
# directory under Emscripten): the page, from the same studio sources as the desktop's.
if(EMSCRIPTEN)
  include(${CMAKE_CURRENT_SOURCE_DIR}/studio/web.cmake)
  return()
endif()

# Static web demos (mrta export-web, the studio's File > Export web demo...): the built
# site copied with a scenario and a policy. Native only: it reads the site from disk.
find_package(nlohmann_json 3.10 REQUIRED)
set(MRTA_EXPORT_SITE_DIR "${PROJECT_SOURCE_DIR}/build-web/site")
if(MRTA_WEB_SITE_DIR)
  set(MRTA_EXPORT_SITE_DIR "${MRTA_WEB_SITE_DIR}")
endif()
add_library(mrta_export STATIC export/web_demo.cpp)
add_library(mrta::export ALIAS mrta_export)
target_include_directories(mrta_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrta_export PUBLIC mrta::sim PRIVATE mrta::infer mrta::io nlohmann_json::nlohmann_json)
target_compile_definitions(mrta_export PRIVATE MRTA_DEFAULT_SITE_DIR="${MRTA_EXPORT_SITE_DIR}")

# The mrta command line: the same libraries as the studio, without ImGui.
find_package(CLI11 REQUIRED)
# mrta report: the SHA-256 of the shipped policies in their MANIFEST.json (libcrypto's EVP).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(mrta_cli_lib STATIC
  cli/common.cpp
  cli/cmd_gen.cpp
  cli/cmd_eval.cpp
  cli/cmd_replay.cpp
  cli/cmd_bench.cpp
  cli/cmd_model.cpp
  cli/cmd_train.cpp
  cli/bench_startup.cpp
  cli/launch.cpp
  cli/cmd_report.cpp
  cli/cmd_share.cpp
  cli/cmd_export_web.cpp
  cli/report/evaluate.cpp
  cli/report/figures.cpp
  cli/report/live.cpp
  cli/report/manifest.cpp
  cli/report/markdown.cpp
  cli/report/text.cpp
  cli/report/search_section.cpp
  cli/progress.cpp)
target_include_directories(mrta_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrta_cli_lib PUBLIC mrta::sim mrta::eval mrta::io mrta::infer mrta::train_io mrta::share mrta::export CLI11::CLI11
                      PRIVATE OpenSSL::Crypto nlohmann_json::nlohmann_json)
# The WebAssembly twin of `mrta bench infer`, when the Emscripten build is known.
set(wasm_bench "")
if(MRTA_WASM_DIR)
  set(wasm_bench "${MRTA_WASM_DIR}/bin/mrta_bench_infer.js")
endif()
target_compile_definitions(mrta_cli_lib PRIVATE MRTA_WASM_BENCH="${wasm_bench}")
add_executable(mrta cli/main.cpp)
target_link_libraries(mrta PRIVATE mrta_cli_lib)
if(TARGET mrta_train_plugin)
  add_dependencies(mrta mrta_train_plugin)  # loaded at run time by the commands that train
endif()

# The desktop studio: Dear ImGui (Debian's libimgui-dev, with the GLFW and OpenGL3
# backend sources it ships), GLFW 3.3, OpenGL 3.3.
option(MRTA_BUILD_STUDIO "Build mrta-studio (needs libimgui-dev, libglfw3-dev, libgl-dev)" ON)
if(MRTA_BUILD_STUDIO)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
  pkg_check_modules(GLFW3 REQUIRED IMPORTED_TARGET glfw3)
  find_package(OpenGL REQUIRED)
  find_package(nlohmann_json REQUIRED)
  set(IMGUI_BACKENDS_DIR "/usr/share/doc/libimgui-dev/examples/backends" CACHE PATH "Dear ImGui backend sources")
  add_library(mrta_imgui_backends STATIC
    ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp
    ${IMGUI_BACKENDS_DIR}/imgui_impl_opengl3.cpp)
  target_include_directories(mrta_imgui_backends PUBLIC /usr/include/imgui /usr/include/imgui/backends)
  target_link_libraries(mrta_imgui_backends PUBLIC PkgConfig::IMGUI PkgConfig::GLFW3 OpenGL::GL ${CMAKE_DL_LIBS})
  target_compile_options(mrta_imgui_backends PRIVATE -w)

  # Everything but main(), so the tests link the same code: the model, the panels, the map
  # renderer, and the desktop's pieces chosen by source file: how jobs run (a worker
  # thread each), the file dialog (ImGui's, over the file system) and the training tab
  # (the trainer, from the LibTorch plugin).
  include(${CMAKE_CURRENT_SOURCE_DIR}/studio/sources.cmake)
  add_library(mrta_studio_lib STATIC
    ${MRTA_STUDIO_COMMON_SOURCES}
    studio/export_demo.cpp
    studio/file_dialog.cpp
    studio/live/job_thread.cpp
    studio/live/metrics_follower.cpp
    studio/panels/training.cpp)
  target_include_directories(mrta_studio_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/studio ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mrta_studio_lib PUBLIC mrta::sim mrta::eval mrta::io mrta::infer mrta::train_io mrta::share
                        mrta::export mrta_imgui_backends nlohmann_json::nlohmann_json)
  target_compile_definitions(mrta_studio_lib PRIVATE MRTA_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
  # The desktop app: the main loop, its offline modes, and the GLFW window.
  add_executable(mrta-studio studio/main.cpp studio/capture.cpp studio/platform/platform_glfw.cpp
                 studio/platform/platform_glfw_gl.cpp)
  target_link_libraries(mrta-studio PRIVATE mrta_studio_lib CLI11::CLI11)
  if(TARGET mrta_train_plugin)
    add_dependencies(mrta-studio mrta_train_plugin)  # loaded when the training tab starts a run
  endif()
endif()
