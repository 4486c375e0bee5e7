find_package(GTest REQUIRED)
include(GoogleTest)

# mrta_add_test(NAME SOURCES... [LABELS l...] [LIBS lib...] [PREFIX p]): one GoogleTest
# binary, every test case registered with CTest under the given labels (named PREFIX
# followed by Suite.Case).
function(mrta_add_test name)
  cmake_parse_arguments(T "" "PREFIX" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${T_LIBS})
  # test_rules replaces operator new/delete with malloc/free to count allocations.
  target_compile_options(${name} PRIVATE -Wno-mismatched-new-delete)
  target_compile_definitions(${name} PRIVATE
    MRTA_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    MRTA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MRTA_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} TEST_PREFIX "${T_PREFIX}" PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

mrta_add_test(test_rules SOURCES sim/test_rules.cpp LABELS unit LIBS mrta::sim)
mrta_add_test(test_policies SOURCES sim/test_policies.cpp LABELS unit LIBS mrta::sim mrta::eval mrta::io)
mrta_add_test(test_statistics SOURCES eval/test_statistics.cpp LABELS unit LIBS mrta::eval)
mrta_add_test(test_generators SOURCES sim/test_generators.cpp LABELS unit LIBS mrta::sim mrta::io)
mrta_add_test(test_timeline SOURCES sim/test_timeline.cpp LABELS unit LIBS mrta::sim)
mrta_add_test(test_dynamic SOURCES sim/test_dynamic.cpp LABELS unit LIBS mrta::sim mrta::eval mrta::io)
mrta_add_test(test_restrict SOURCES sim/test_restrict.cpp LABELS unit LIBS mrta::sim)
find_package(Threads REQUIRED)
mrta_add_test(test_scenario_io SOURCES io/test_scenario_io.cpp io/test_fuzz.cpp io/test_files.cpp LABELS unit
              LIBS mrta::sim mrta::io Threads::Threads)

# Share links: the format's round trips, lengths and messages (tests/share), and
# `mrta share` end to end.
mrta_add_test(test_share_link SOURCES share/test_share_link.cpp LABELS unit PREFIX "share."
              LIBS mrta::share mrta::io)
add_test(NAME cli_share
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_share.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta
          ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/../shared)
set_tests_properties(cli_share PROPERTIES LABELS "cli")
# Static web demo folders (app/export): what they hold and what is refused.
mrta_add_test(test_web_demo SOURCES export/test_web_demo.cpp LABELS unit PREFIX "export."
              LIBS mrta::export mrta::io nlohmann_json::nlohmann_json)

# The command line, end to end.
add_test(NAME cli_end_to_end
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta
          ${PROJECT_SOURCE_DIR}/../shared)
set_tests_properties(cli_end_to_end PROPERTIES LABELS "cli" SKIP_RETURN_CODE 77)
# mrta report: Markdown and gnuplot figures (skipped without gnuplot).
add_test(NAME cli_report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_report.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta)
set_tests_properties(cli_report PROPERTIES LABELS "cli" SKIP_RETURN_CODE 77)
# assets/policies/MANIFEST.json against the files, the logs and docs/results/results.csv.
find_package(nlohmann_json 3.10 REQUIRED)
mrta_add_test(test_manifest SOURCES cli/test_manifest.cpp LABELS unit PREFIX "manifest."
              LIBS mrta_cli_lib mrta::train_io nlohmann_json::nlohmann_json)

# WebAssembly: the Emscripten build's smoke program must print exactly what the native one does.
if(MRTA_WASM_DIR)
  add_test(NAME web_sim_smoke
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/test_wasm_smoke.sh
            ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta_sim_smoke ${MRTA_WASM_DIR}/bin/mrta_sim_smoke.js)
  set_tests_properties(web_sim_smoke PROPERTIES LABELS "web")
  if(MRTA_WITH_TORCH)
    add_test(NAME web_infer_trace
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/test_wasm_infer.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta
              ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta_infer_smoke ${MRTA_WASM_DIR}/bin/mrta_infer_smoke.js)
    set_tests_properties(web_infer_trace PROPERTIES LABELS "web;parity")
  endif()
  # The studio's page in Debian's Chromium (playwright-core from tests/web/node_modules,
  # installed by scripts/setup.sh), served on 127.0.0.1; skipped (77) only where Chromium
  # cannot start.
  set(MRTA_WEB_SITE_DIR "${MRTA_WASM_DIR}/site" CACHE PATH "The web studio's site (scripts/build.sh: build-web/site)")
  find_program(MRTA_NODE node REQUIRED)
  add_test(NAME web_studio_browser
    COMMAND ${MRTA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/web/test_studio_web.mjs ${MRTA_WEB_SITE_DIR}
            ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta)
  set_tests_properties(web_studio_browser PROPERTIES LABELS "web;gui" SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
endif()

# The independent Python implementation of the rules (used by cli_end_to_end) checks
# itself on hand-computed traces first.
add_test(NAME check_traces_selftest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_check_traces.sh)
set_tests_properties(check_traces_selftest PROPERTIES LABELS "unit")

# The networks: weight files, Eigen against LibTorch; the training files.
mrta_add_test(test_weights SOURCES model/test_weights.cpp model/test_weights_steps.cpp model/test_untrusted.cpp LABELS unit LIBS mrta::infer)
mrta_add_test(test_metrics SOURCES model/test_metrics.cpp LABELS unit LIBS mrta::train_io)
# Test-time search: symmetries, plans flown back, determinism, specs (docs/search.md).
mrta_add_test(test_search SOURCES model/test_search.cpp model/test_search_pieces.cpp LABELS unit LIBS mrta::infer mrta::eval)
mrta_add_test(test_search_dynamic SOURCES model/test_search_dynamic.cpp LABELS unit LIBS mrta::infer mrta::eval)
mrta_add_test(test_scale_features SOURCES model/test_scale_features.cpp LABELS unit LIBS mrta::infer)
if(MRTA_WITH_TORCH)
  find_package(Torch REQUIRED)
  mrta_add_test(test_parity SOURCES model/test_parity.cpp model/test_parity_batched.cpp model/test_parity_dynamic.cpp LABELS parity LIBS mrta::infer mrta::train ${TORCH_LIBRARIES})
  target_include_directories(test_parity PRIVATE ${PROJECT_SOURCE_DIR}/model/train/src)
  target_compile_options(test_parity PRIVATE -Wno-unused-parameter)
  mrta_add_test(test_trainer SOURCES model/test_trainer.cpp model/test_imitation.cpp model/test_selection.cpp
                LABELS unit LIBS mrta::infer mrta::train mrta::io)
  mrta_add_test(test_recipe SOURCES model/test_recipe.cpp LABELS unit LIBS mrta::infer mrta::train)
  # Data-parallel training on c10d's Gloo, end to end on loopback (2 ranks of mrta train).
  mrta_add_test(test_distributed SOURCES model/test_distributed.cpp LABELS distributed LIBS mrta::infer mrta::train)
  target_include_directories(test_distributed PRIVATE ${PROJECT_SOURCE_DIR}/model/train/src)
  add_dependencies(test_distributed mrta)
  mrta_add_test(test_nets SOURCES model/test_nets.cpp LABELS unit LIBS mrta::train ${TORCH_LIBRARIES})
  target_include_directories(test_nets PRIVATE ${PROJECT_SOURCE_DIR}/model/train/src)
  target_compile_options(test_nets PRIVATE -Wno-unused-parameter)
endif()

# The kernels' narrower variants, forced (MRTA_ISA; docs/model.md, "Instruction sets"):
# the runs above use the widest variant this CPU has. Eigen against LibTorch (the
# inference kernels and the trainer's), the trainer's fused kernels against LibTorch's
# unfused ops, the greedy traces of every variant against each other and against
# WebAssembly's. A variant this CPU cannot run is skipped.
if(NOT MRTA_NATIVE_ARCH)
  add_test(NAME isa_traces
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/model/test_isa_traces.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta
            ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta_infer_smoke)
  set_tests_properties(isa_traces PROPERTIES LABELS "parity")
endif()
if(NOT MRTA_NATIVE_ARCH AND MRTA_WITH_TORCH)
  foreach(isa generic avx2)
    add_test(NAME parity_isa_${isa} COMMAND test_parity)
    add_test(NAME nets_isa_${isa} COMMAND test_nets)
    set_tests_properties(parity_isa_${isa} nets_isa_${isa} PROPERTIES LABELS "parity" ENVIRONMENT MRTA_ISA=${isa}
                         SKIP_REGULAR_EXPRESSION "this CPU lacks")
    if(MRTA_WASM_DIR)
      add_test(NAME web_infer_trace_isa_${isa}
        COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/test_wasm_infer.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta
                ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta_infer_smoke ${MRTA_WASM_DIR}/bin/mrta_infer_smoke.js)
      set_tests_properties(web_infer_trace_isa_${isa} PROPERTIES LABELS "web;parity" ENVIRONMENT MRTA_ISA=${isa}
                           SKIP_REGULAR_EXPRESSION "this CPU lacks")
    endif()
  endforeach()
endif()

# The studio: its model (document, planner, settings) in GoogleTest, and the app itself
# under Xvfb with real X input (skipped only when no X server can start).
if(TARGET mrta-studio)
  mrta_add_test(test_studio SOURCES studio/test_studio.cpp LABELS unit LIBS mrta_studio_lib)
  mrta_add_test(test_what_if SOURCES studio/test_what_if.cpp LABELS unit LIBS mrta_studio_lib)
  mrta_add_test(test_follow SOURCES studio/test_follow.cpp LABELS unit LIBS mrta_studio_lib)
  mrta_add_test(test_map_view SOURCES studio/test_map_view.cpp LABELS unit LIBS mrta_studio_lib)
  # Share links in the studio's model: --open and "Copy share link".
  mrta_add_test(test_studio_share SOURCES share/test_studio_share.cpp LABELS unit PREFIX "share." LIBS mrta_studio_lib)
  # Debian's python3 (with python3-pil), not whatever python3 comes first on PATH.
  find_program(MRTA_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
  add_test(NAME studio_gui
    COMMAND ${MRTA_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/studio/test_studio_gui.py
            ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta-studio ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/mrta)
  set_tests_properties(studio_gui PROPERTIES LABELS "gui" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# The standing fuzz and abuse suite (label fuzz; a few minutes on 2 cores; each test prints
# its counts: cases, accepted, clear errors, unclear errors, crashes, hangs, data lost):
# mutated inputs of every reader and the special paths of every writer (each case in a
# forked child under a time and a memory limit), the command line, and killed and
# concurrent training runs.
add_executable(mrta_fuzz_inputs fuzz/fuzz_inputs.cpp)
target_link_libraries(mrta_fuzz_inputs PRIVATE mrta::io mrta::infer mrta::train_io mrta::share)
target_compile_definitions(mrta_fuzz_inputs PRIVATE MRTA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(mrta_fuzz_outputs fuzz/fuzz_outputs.cpp)
target_link_libraries(mrta_fuzz_outputs PRIVATE mrta::io mrta::infer mrta::train_io Threads::Threads)
set_target_properties(mrta_fuzz_inputs mrta_fuzz_outputs PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME fuzz_inputs COMMAND mrta_fuzz_inputs)
add_test(NAME fuzz_outputs COMMAND mrta_fuzz_outputs)
set(fuzz_studio "")
if(TARGET mrta-studio)
  set(fuzz_studio $<TARGET_FILE:mrta-studio>)
endif()
add_test(NAME fuzz_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/abuse_cli.sh $<TARGET_FILE:mrta> ${fuzz_studio})
# The time limits allow for a machine shared with other work: on an idle 2-core machine
# the four take about three minutes of CPU (docs/hardening.md).
set_tests_properties(fuzz_inputs fuzz_outputs PROPERTIES LABELS "fuzz" TIMEOUT 600)
set_tests_properties(fuzz_cli PROPERTIES LABELS "fuzz" TIMEOUT 1800)
if(MRTA_WITH_TORCH)
  add_test(NAME fuzz_training COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/abuse_train.sh $<TARGET_FILE:mrta>)
  set_tests_properties(fuzz_training PROPERTIES LABELS "fuzz" TIMEOUT 600)
endif()
