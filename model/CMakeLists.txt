# mrta_infer: the networks' inference half on Eigen (no LibTorch; builds with em++).
if(EMSCRIPTEN)
  # Eigen is header-only C++: em++ uses Debian's headers directly (the toolchain's
  # package search is confined to its sysroot).
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES /usr/include/eigen3)
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
add_library(mrta_infer
  infer/src/blas.cpp
  infer/src/config.cpp
  infer/src/weights.cpp
  infer/src/features.cpp
  infer/src/network.cpp
  infer/src/policy.cpp
  infer/src/timing.cpp)
add_library(mrta::infer ALIAS mrta_infer)
target_include_directories(mrta_infer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/infer/include)
target_link_libraries(mrta_infer PUBLIC mrta::sim mrta::eval PRIVATE Eigen3::Eigen)
if(NOT EMSCRIPTEN)
  target_link_libraries(mrta_infer PRIVATE ${CMAKE_DL_LIBS})  # dlsym: the process's OpenBLAS, if any
endif()
if(EMSCRIPTEN)
  # WebAssembly SIMD128 through LLVM's vectoriser. Eigen 3.4's SSE path cannot be
  # used: with clang it emits x86 inline asm (see docs/model.md), so Eigen runs its
  # scalar code here and -msimd128 vectorises the loops.
  target_compile_options(mrta_infer PRIVATE -msimd128 -O3 -ffp-contract=fast)
  target_compile_definitions(mrta_infer PRIVATE EIGEN_DONT_VECTORIZE)
  target_link_options(mrta_infer INTERFACE -msimd128)
elseif(MRTA_NATIVE_ARCH)
  # Eigen picks AVX2/FMA kernels when the compiler may use them.
  target_compile_options(mrta_infer PRIVATE -march=native -ffp-contract=fast -Wno-maybe-uninitialized)
endif()

# mrta_train_io: what the CLI, the studio and the report know of training without
# LibTorch: the settings (config.h), the metrics record (metrics.h), recipes (recipe.h),
# runs on a thread (trainer_thread.h) and the loader of the training library (library.h).
if(NOT EMSCRIPTEN)
  find_package(nlohmann_json 3.10 REQUIRED)
  add_library(mrta_train_io train/src/config.cpp train/src/metrics.cpp train/src/recipe.cpp train/src/recipe_run.cpp
    train/src/trainer_thread.cpp train/src/library_loader.cpp)
  add_library(mrta::train_io ALIAS mrta_train_io)
  target_include_directories(mrta_train_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/train/include)
  target_link_libraries(mrta_train_io PUBLIC mrta::infer PRIVATE mrta::io nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
endif()

# mrta_train: LibTorch networks, initialisation, the trainer and recipe runs.
if(MRTA_WITH_TORCH)
  find_package(Torch REQUIRED)
  find_package(Boost 1.70 REQUIRED)  # header-only: Boost.Math's Student t distribution
  find_package(OpenMP REQUIRED)
  add_library(mrta_train
    train/src/nets.cpp train/src/bmm.cpp
    train/src/rollout.cpp train/src/teachers.cpp train/src/problems.cpp train/src/baselines.cpp
    train/src/selection.cpp train/src/init_from.cpp
    train/src/trainer.cpp train/src/bench.cpp train/src/library.cpp
    train/src/trainer_dist.cpp train/src/rendezvous.cpp train/src/communicator.cpp)
  add_library(mrta::train ALIAS mrta_train)
  target_include_directories(mrta_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/train/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/train/src)
  target_link_libraries(mrta_train PUBLIC mrta::infer mrta::train_io PRIVATE mrta::io ${TORCH_LIBRARIES} Boost::headers nlohmann_json::nlohmann_json)
  # LibTorch's headers warn a lot under -Wextra; they are not ours.
  target_compile_options(mrta_train PRIVATE -Wno-unused-parameter)
  # The batched products (bmm.cpp): at::parallel_for is inlined from LibTorch's headers
  # and needs OpenMP (LibTorch's own backend) to run on more than one thread; Eigen's
  # kernels there are serial and, like mrta_infer's, vectorised for this machine.
  target_link_libraries(mrta_train PRIVATE ${OpenMP_CXX_LIBRARIES} Eigen3::Eigen)
  set(bmm_options ${OpenMP_CXX_FLAGS})
  if(MRTA_NATIVE_ARCH)
    list(APPEND bmm_options -march=native -Wno-maybe-uninitialized)
  endif()
  set_source_files_properties(train/src/bmm.cpp PROPERTIES COMPILE_OPTIONS "${bmm_options}")
endif()

# libmrta_train_plugin.so: the LibTorch half, which `mrta` and the studio load only for
# the commands that train (library.h). Its copies of the project's static libraries stay
# inside it (--exclude-libs), so the host's and its own never mix.
if(MRTA_WITH_TORCH)
  add_library(mrta_train_plugin SHARED train/src/plugin.cpp)
  target_link_libraries(mrta_train_plugin PRIVATE mrta::train)
  target_link_options(mrta_train_plugin PRIVATE -Wl,--exclude-libs,ALL)
  set_target_properties(mrta_train_plugin PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                                                     CXX_VISIBILITY_PRESET hidden)
endif()
