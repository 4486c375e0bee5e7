# mrta_infer: the networks' inference half on Eigen (no LibTorch; builds with em++).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(mrta_infer
  infer/src/config.cpp
  infer/src/weights.cpp
  infer/src/features.cpp
  infer/src/network.cpp
  infer/src/policy.cpp
  infer/src/timing.cpp)
add_library(mrta::infer ALIAS mrta_infer)
target_include_directories(mrta_infer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/infer/include)
target_link_libraries(mrta_infer PUBLIC mrta::sim PRIVATE Eigen3::Eigen)
if(MRTA_NATIVE_ARCH AND NOT EMSCRIPTEN)
  # Eigen picks AVX2/FMA kernels when the compiler may use them.
  target_compile_options(mrta_infer PRIVATE -march=native -ffp-contract=fast -Wno-maybe-uninitialized)
endif()

# mrta_train: LibTorch networks, initialisation and the weight-file writer.
if(MRTA_WITH_TORCH)
  find_package(Torch REQUIRED)
  add_library(mrta_train train/src/nets.cpp)
  add_library(mrta::train ALIAS mrta_train)
  target_include_directories(mrta_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/train/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/train/src)
  target_link_libraries(mrta_train PUBLIC mrta::infer PRIVATE ${TORCH_LIBRARIES})
  # LibTorch's headers warn a lot under -Wextra; they are not ours.
  target_compile_options(mrta_train PRIVATE -Wno-unused-parameter)
endif()
