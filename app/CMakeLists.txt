# The mrta command line: the same libraries as the studio, without ImGui.
find_package(CLI11 REQUIRED)
add_library(mrta_cli_lib STATIC
  cli/common.cpp
  cli/cmd_gen.cpp
  cli/cmd_eval.cpp
  cli/cmd_replay.cpp
  cli/cmd_bench.cpp
  cli/progress.cpp)
target_include_directories(mrta_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrta_cli_lib PUBLIC mrta::sim mrta::io CLI11::CLI11)
add_executable(mrta cli/main.cpp)
target_link_libraries(mrta PRIVATE mrta_cli_lib)
