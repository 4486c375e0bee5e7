# A whole-mission smoke program, built natively and with em++; the native test suite
# runs the WebAssembly build under node and compares its output with the native one.
add_executable(mrta_sim_smoke smoke/sim_smoke.cpp)
target_link_libraries(mrta_sim_smoke PRIVATE mrta::sim)
if(EMSCRIPTEN)
  set_target_properties(mrta_sim_smoke PROPERTIES SUFFIX ".js")
  target_link_options(mrta_sim_smoke PRIVATE -sENVIRONMENT=node -sEXIT_RUNTIME=1)
endif()
