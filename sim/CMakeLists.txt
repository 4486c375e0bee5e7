# mrta_sim: the simulator, generators, classical policies. Standard library only.
add_library(mrta_sim
  src/scenario.cpp
  src/files.cpp
  src/rng.cpp
  src/mission.cpp
  src/batch.cpp
  src/timeline.cpp
  src/classical.cpp
  src/generators.cpp
  src/evaluate.cpp
  src/symmetry.cpp
  src/restrict.cpp)
add_library(mrta::sim ALIAS mrta_sim)
target_include_directories(mrta_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
if(EMSCRIPTEN)
  # The file readers report a bad file by throwing, and the web studio catches it and
  # shows the message: C++ exceptions on (em++ cannot catch by default), as WebAssembly's
  # own exception handling (no JavaScript on the hot paths). PUBLIC: everything built on
  # the simulator agrees.
  target_compile_options(mrta_sim PUBLIC -fwasm-exceptions)
  target_link_options(mrta_sim PUBLIC -fwasm-exceptions)
endif()

# mrta_eval: flying policies on many missions in parallel, and paired statistics. Standard
# library only (one worker and no thread under em++'s single-threaded build).
add_library(mrta_eval eval/src/parallel.cpp eval/src/evaluate.cpp eval/src/statistics.cpp)
add_library(mrta::eval ALIAS mrta_eval)
find_package(Threads REQUIRED)
target_include_directories(mrta_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/eval/include)
target_link_libraries(mrta_eval PUBLIC mrta::sim Threads::Threads)

# mrta_io: scenario and trace files (nlohmann-json, header-only).
if(EMSCRIPTEN)
  # em++ uses Debian's headers directly (the toolchain's package search is confined to
  # its sysroot), through a directory holding only them: /usr/include itself would let
  # the host's C library headers in.
  set(host_headers ${CMAKE_BINARY_DIR}/host-headers)
  file(MAKE_DIRECTORY ${host_headers})
  file(CREATE_LINK /usr/include/nlohmann ${host_headers}/nlohmann SYMBOLIC)
  add_library(nlohmann_json::nlohmann_json INTERFACE IMPORTED GLOBAL)
  set_target_properties(nlohmann_json::nlohmann_json PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${host_headers})
else()
  find_package(nlohmann_json 3.10 REQUIRED)
endif()
add_library(mrta_io io/src/scenario_io.cpp io/src/trace_io.cpp)
add_library(mrta::io ALIAS mrta_io)
target_include_directories(mrta_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/io/include)
target_link_libraries(mrta_io PUBLIC mrta::sim PRIVATE nlohmann_json::nlohmann_json)
