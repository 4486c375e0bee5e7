# Whole-mission smoke programs and the inference bench, built natively and with em++.
# The native test suite runs the WebAssembly builds under node and compares their
# output with the native ones.
add_executable(mrta_sim_smoke smoke/sim_smoke.cpp)
target_link_libraries(mrta_sim_smoke PRIVATE mrta::sim)
add_executable(mrta_infer_smoke smoke/infer_smoke.cpp)
target_link_libraries(mrta_infer_smoke PRIVATE mrta::infer)
add_executable(mrta_bench_infer smoke/bench_infer.cpp)
target_link_libraries(mrta_bench_infer PRIVATE mrta::infer)
if(EMSCRIPTEN)
  foreach(t mrta_sim_smoke mrta_infer_smoke mrta_bench_infer)
    set_target_properties(${t} PROPERTIES SUFFIX ".js")
    # NODERAWFS: the programs read weight files from the host's file system under node.
    target_link_options(${t} PRIVATE -sENVIRONMENT=node -sEXIT_RUNTIME=1 -sNODERAWFS=1 -sALLOW_MEMORY_GROWTH=1)
  endforeach()
endif()

# The studio's own UI as a web page (app/studio/web.cmake): under Emscripten the app
# directory holds only it (the top level adds app/ for the native command line).
if(EMSCRIPTEN)
  add_subdirectory(${PROJECT_SOURCE_DIR}/app ${CMAKE_BINARY_DIR}/app)
endif()
