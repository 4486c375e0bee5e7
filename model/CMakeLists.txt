# mrta_infer: the networks' inference half on Eigen (no LibTorch; builds with em++).
if(EMSCRIPTEN)
  # Eigen is header-only C++: em++ uses Debian's headers directly (the toolchain's
  # package search is confined to its sysroot).
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES /usr/include/eigen3)
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

# The hot kernels come in instruction-set variants (docs/model.md, "Instruction sets"),
# one of which a process runs (infer/src/isa.cpp). A portable build (the default) holds
# three: generic, for the toolchain's baseline (Debian's: x86-64, SSE2), avx2
# (x86-64-v3) and avx512 (x86-64-v4); MRTA_NATIVE_ARCH builds one for this machine, the
# web build one for SIMD128.
if(EMSCRIPTEN)
  set(MRTA_ISAS generic)
elseif(MRTA_NATIVE_ARCH)
  set(MRTA_ISAS native)
else()
  set(MRTA_ISAS generic avx2 avx512)
endif()
set(MRTA_ISA_FLAGS_generic "")
set(MRTA_ISA_FLAGS_avx2 -march=x86-64-v3)
set(MRTA_ISA_FLAGS_avx512 -march=x86-64-v4)
set(MRTA_ISA_FLAGS_native -march=native)

# mrta_add_isa_kernels(TARGET SOURCE [FP_CONTRACT off|fast] [LIBS lib...]): SOURCE compiled
# once per variant in MRTA_ISAS, into namespace mrta::<...>::isa_<variant>
# (MRTA_ISA_NAMESPACE), with that variant's -march, -ffp-contract (default fast: fused
# multiply-adds where the variant has them; x86-64 itself has none), TARGET's include
# directories and the usage requirements of LIBS, and added to TARGET, which gets
# MRTA_HAS_ISA_<VARIANT> for its dispatch.
#
# Each variant's object is then partially linked with its COMDAT groups dissolved
# (ld -r --force-group-allocation) and every symbol made local but its namespace's
# entry points (objcopy -G). Without that, the inline functions and template instances a
# variant shares with the other variants and the rest of the program (Eigen's products,
# std::vector<float>'s members, the project's inline functions) are merged by the linker,
# which keeps one copy of each: an AVX-512 one called from generic code on a CPU without
# AVX-512 (SIGILL), or a generic one in the AVX-512 path. A namespace renames only our
# own code, and -fvisibility=hidden does not stop a static link's merging (nor apply to
# namespace std, declared visible). So each variant keeps private copies of what it uses.
function(mrta_add_isa_kernels target source)
  cmake_parse_arguments(K "" "FP_CONTRACT" "LIBS" ${ARGN})
  if(NOT DEFINED K_FP_CONTRACT)
    set(K_FP_CONTRACT fast)
  endif()
  get_filename_component(name ${source} NAME_WE)
  foreach(isa ${MRTA_ISAS})
    string(TOUPPER ${isa} upper)
    target_compile_definitions(${target} PRIVATE MRTA_HAS_ISA_${upper})
    if(EMSCRIPTEN)
      # One variant and nothing to keep apart: compiled as part of TARGET, with its options.
      target_sources(${target} PRIVATE ${source})
      set_source_files_properties(${source} PROPERTIES COMPILE_DEFINITIONS MRTA_ISA_NAMESPACE=isa_${isa})
      continue()
    endif()
    set(objects ${target}_${name}_${isa})
    add_library(${objects} OBJECT ${source})
    target_include_directories(${objects} PRIVATE $<TARGET_PROPERTY:${target},INCLUDE_DIRECTORIES>)
    target_link_libraries(${objects} PRIVATE ${K_LIBS})
    target_compile_definitions(${objects} PRIVATE MRTA_ISA_NAMESPACE=isa_${isa})
    # -fno-gnu-unique: the static variables of inline functions (Eigen's cache
    # sizes) become weak symbols, which objcopy makes local, instead of "unique" ones,
    # which it leaves global. Eigen's AVX code warns of maybe-uninitialised packets.
    target_compile_options(${objects} PRIVATE ${MRTA_ISA_FLAGS_${isa}} -ffp-contract=${K_FP_CONTRACT} -fno-gnu-unique
                                              -Wno-maybe-uninitialized)
    set(private ${CMAKE_CURRENT_BINARY_DIR}/${objects}.o)
    add_custom_command(OUTPUT ${private}
      COMMAND ${CMAKE_LINKER} -r --force-group-allocation $<TARGET_OBJECTS:${objects}> -o ${private}.r
      COMMAND ${CMAKE_OBJCOPY} --wildcard --keep-global-symbol=_ZN4mrta*isa_${isa}* ${private}.r ${private}
      DEPENDS $<TARGET_OBJECTS:${objects}>
      COMMENT "Keeping the ${isa} variant of ${source} to itself"
      VERBATIM COMMAND_EXPAND_LISTS)
    target_sources(${target} PRIVATE ${private})
  endforeach()
endfunction()

add_library(mrta_infer
  infer/src/blas.cpp
  infer/src/config.cpp
  infer/src/weights.cpp
  infer/src/features.cpp
  infer/src/isa.cpp
  infer/src/network.cpp
  infer/src/policy.cpp
  infer/src/search.cpp
  infer/src/search_policy.cpp
  infer/src/search_sweep.cpp
  infer/src/timing.cpp
  infer/src/training_range.cpp)
add_library(mrta::infer ALIAS mrta_infer)
target_include_directories(mrta_infer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/infer/include)
target_link_libraries(mrta_infer PUBLIC mrta::sim mrta::eval PRIVATE Eigen3::Eigen)
mrta_add_isa_kernels(mrta_infer infer/src/network_kernels.cpp LIBS Eigen3::Eigen)
if(NOT EMSCRIPTEN)
  target_link_libraries(mrta_infer PRIVATE ${CMAKE_DL_LIBS})  # dlsym: the process's OpenBLAS, if any
endif()
if(EMSCRIPTEN)
  # WebAssembly SIMD128. Eigen 3.4's SSE path cannot be used: with clang it emits x86
  # inline asm (see docs/model.md), so Eigen runs its scalar code here, -msimd128 lets
  # LLVM vectorise its loops, and the products and decision loops that take the time have
  # SIMD128 kernels of their own (infer/src/network_simd128.h).
  target_compile_options(mrta_infer PRIVATE -msimd128 -O3 -ffp-contract=fast)
  target_compile_definitions(mrta_infer PRIVATE EIGEN_DONT_VECTORIZE)
  target_link_options(mrta_infer INTERFACE -msimd128)
elseif(MRTA_NATIVE_ARCH)
  # For this machine only, as its kernels.
  target_compile_options(mrta_infer PRIVATE -march=native -ffp-contract=fast -Wno-maybe-uninitialized)
endif()

# mrta_train_metrics: the metrics record of a training run (metrics.h), standard C++ and
# nlohmann-json only, so the web page reads metrics.jsonl with the trainer's own reader.
if(NOT EMSCRIPTEN)
  find_package(nlohmann_json 3.10 REQUIRED)  # under Emscripten: sim/CMakeLists.txt's
endif()
add_library(mrta_train_metrics train/src/metrics.cpp)
add_library(mrta::train_metrics ALIAS mrta_train_metrics)
target_include_directories(mrta_train_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/train/include)
target_link_libraries(mrta_train_metrics PRIVATE mrta::sim nlohmann_json::nlohmann_json)
if(EMSCRIPTEN)
  target_compile_options(mrta_train_metrics PRIVATE -fwasm-exceptions)  # as mrta_sim's
endif()

# mrta_train_io: what the CLI, the studio and the report know of training without
# LibTorch: the settings (config.h), the metrics record (mrta_train_metrics), recipes
# (recipe.h), runs on a thread (trainer_thread.h) and the loader of the training library
# (library.h).
if(NOT EMSCRIPTEN)
  add_library(mrta_train_io train/src/config.cpp train/src/recipe.cpp train/src/recipe_run.cpp
    train/src/run_lock.cpp
    train/src/trainer_thread.cpp train/src/library_loader.cpp)
  add_library(mrta::train_io ALIAS mrta_train_io)
  target_include_directories(mrta_train_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/train/include)
  target_link_libraries(mrta_train_io PUBLIC mrta::infer mrta::train_metrics
                        PRIVATE mrta::io nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
endif()

# mrta_train: LibTorch networks, initialisation, the trainer and recipe runs.
if(MRTA_WITH_TORCH)
  find_package(Torch REQUIRED)
  find_package(Boost 1.70 REQUIRED)  # header-only: Boost.Math's Student t distribution
  find_package(OpenMP REQUIRED)
  add_library(mrta_train
    train/src/nets.cpp train/src/bmm.cpp
    train/src/rollout.cpp train/src/known_sets.cpp train/src/teachers.cpp train/src/problems.cpp train/src/baselines.cpp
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
  # and needs OpenMP (LibTorch's own backend) to run on more than one thread. The Eigen
  # kernels each thread runs there (bmm_kernels.cpp) are serial, in variants as mrta_infer's,
  # and as before without contraction of the scalar code (Eigen's own FMA packets remain).
  target_link_libraries(mrta_train PRIVATE ${OpenMP_CXX_LIBRARIES})
  set_source_files_properties(train/src/bmm.cpp PROPERTIES COMPILE_OPTIONS "${OpenMP_CXX_FLAGS}")
  mrta_add_isa_kernels(mrta_train train/src/bmm_kernels.cpp FP_CONTRACT off LIBS Eigen3::Eigen mrta::infer)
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
