# The mrta command line: the same libraries as the studio, without ImGui.
find_package(CLI11 REQUIRED)
add_library(mrta_cli_lib STATIC
  cli/common.cpp
  cli/cmd_gen.cpp
  cli/cmd_eval.cpp
  cli/cmd_replay.cpp
  cli/cmd_bench.cpp
  cli/cmd_model.cpp
  cli/cmd_train.cpp
  cli/progress.cpp)
target_include_directories(mrta_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrta_cli_lib PUBLIC mrta::sim mrta::io mrta::infer CLI11::CLI11)
# The WebAssembly twin of `mrta bench infer`, when the Emscripten build is known.
set(wasm_bench "")
if(MRTA_WASM_DIR)
  set(wasm_bench "${MRTA_WASM_DIR}/bin/mrta_bench_infer.js")
endif()
target_compile_definitions(mrta_cli_lib PRIVATE MRTA_WASM_BENCH="${wasm_bench}")
if(MRTA_WITH_TORCH)
  target_link_libraries(mrta_cli_lib PUBLIC mrta::train)
  target_compile_definitions(mrta_cli_lib PRIVATE MRTA_WITH_TORCH)
endif()
add_executable(mrta cli/main.cpp)
target_link_libraries(mrta PRIVATE mrta_cli_lib)
