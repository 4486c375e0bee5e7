cmake_minimum_required(VERSION 3.20)
project(mrta_studio VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(MRTA_BUILD_CLI "Build the mrta command line" ON)
option(MRTA_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MRTA_WITH_TORCH "Build the LibTorch half (training, mrta init)" ON)
# Off: portable binaries (the toolchain's baseline, x86-64 on Debian) whose hot kernels
# come in generic, AVX2 and AVX-512 variants chosen at run time (docs/model.md,
# "Instruction sets"). On: the inference core and kernels for this machine only.
option(MRTA_NATIVE_ARCH "Compile the inference core and kernels for this machine's CPU only (-march=native)" OFF)
set(MRTA_WASM_DIR "" CACHE PATH "Build directory of the Emscripten build (enables the web smoke tests)")

if(EMSCRIPTEN)
  # The web build is the inference-only core: no CLI, no GoogleTest, no LibTorch.
  set(MRTA_BUILD_CLI OFF)
  set(MRTA_BUILD_TESTS OFF)
  set(MRTA_WITH_TORCH OFF)
endif()

# The training plugin (model/) links the static libraries into a shared object.
if(NOT EMSCRIPTEN)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# Identical arithmetic natively and in WebAssembly: no fused multiply-add contraction.
# -fno-math-errno lets sqrt vectorise; it changes no result.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-math-errno)

add_subdirectory(sim)
add_subdirectory(model)
add_subdirectory(web)
if(MRTA_BUILD_CLI)
  add_subdirectory(app)
endif()
if(MRTA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
