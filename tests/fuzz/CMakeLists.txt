# libFuzzer targets of the readers of hostile input (tests/fuzz/README.md; scripts/fuzz.sh builds
# them in build-fuzz/ and runs them). Configured only with -DRDPN_BUILD_FUZZERS=ON and clang.
#
# Every static library of render/ and train/ is compiled with coverage instrumentation
# (-fsanitize=fuzzer-no-link) and ASan + UBSan (no recovery), so libFuzzer sees the project's
# branches and any memory error or undefined behaviour in them stops the run; the harnesses link
# -fsanitize=fuzzer,address,undefined. System libraries (yaml-cpp, nlohmann_json headers aside,
# assimp, OpenCV, OpenEXR, libdeflate, LibTorch) are used as Debian ships them: not instrumented,
# linked normally (LibTorch is gcc/libstdc++; clang here uses libstdc++ too).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RDPN_BUILD_FUZZERS needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does)")
endif()

# _GLIBCXX_ASSERTIONS: bounds-checked operator[] of the standard containers, and no NDEBUG in
# scripts/fuzz.sh's build type, so assert() and Eigen's index checks are live.
set(RDPN_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=all
                       -fno-omit-frame-pointer -gline-tables-only -D_GLIBCXX_ASSERTIONS)

# Instrument every library and binary already defined under render/ and train/ (the same flags
# on all of them: train/ shares one precompiled header).
foreach(dir render train)
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt OR
     (dir STREQUAL "train" AND NOT TARGET rdpn_train))
    continue()
  endif()
  get_property(dir_targets DIRECTORY ${PROJECT_SOURCE_DIR}/${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS dir_targets)
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "STATIC_LIBRARY" OR type STREQUAL "EXECUTABLE")
      target_compile_options(${t} PRIVATE -fsanitize=fuzzer-no-link ${RDPN_FUZZ_SANITIZE})
    endif()
    if(type STREQUAL "EXECUTABLE")
      target_link_options(${t} PRIVATE -fsanitize=address,undefined)
    endif()
  endforeach()
endforeach()

add_custom_target(rdpn_fuzzers)

# The harnesses' shared helpers (fuzz_common.h).
add_library(rdpn_fuzz_common STATIC fuzz_common.cc)
target_include_directories(rdpn_fuzz_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(rdpn_fuzz_common PRIVATE ${RDPN_WARNINGS} -fsanitize=fuzzer-no-link
                                                ${RDPN_FUZZ_SANITIZE})

# rdpn_fuzzer(<name> <library>...): fuzz_<name> from fuzz_<name>.cc.
function(rdpn_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cc)
  # Compiled as the libraries are (their precompiled header fits), linked with libFuzzer's main.
  target_compile_options(fuzz_${name} PRIVATE ${RDPN_WARNINGS} -fsanitize=fuzzer-no-link
                                              ${RDPN_FUZZ_SANITIZE})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE rdpn_fuzz_common ${ARGN})
  add_dependencies(rdpn_fuzzers fuzz_${name})
endfunction()

rdpn_fuzzer(ply rdpn_render_models)
rdpn_fuzzer(mesh_import rdpn_render_models)
rdpn_fuzzer(camera_json rdpn_render_io)
rdpn_fuzzer(scene_gt rdpn_render_io)
rdpn_fuzzer(scene_camera rdpn_render_io)
rdpn_fuzzer(scene_gt_info rdpn_render_io)
rdpn_fuzzer(models_info rdpn_render_models)
rdpn_fuzzer(anchors_json rdpn_render_models)
rdpn_fuzzer(symmetries rdpn_render_models)
rdpn_fuzzer(recipe rdpn_render_scene)
rdpn_fuzzer(label_exr rdpn_render_io)
rdpn_fuzzer(png rdpn_render_io)
# Writes the label file seeds of corpus/label_exr (run once by hand; not a fuzzer).
add_executable(rdpn_fuzz_label_seeds make_label_seeds.cc)
target_compile_options(rdpn_fuzz_label_seeds PRIVATE ${RDPN_WARNINGS} -fsanitize=fuzzer-no-link
                                                     ${RDPN_FUZZ_SANITIZE})
target_link_options(rdpn_fuzz_label_seeds PRIVATE -fsanitize=address,undefined)
target_link_libraries(rdpn_fuzz_label_seeds PRIVATE rdpn_render_io)

if(TARGET rdpn_train_training)
  find_package(Torch REQUIRED)  # its imported targets are visible only where it is found
  rdpn_fuzzer(train_config rdpn_train_training)
  rdpn_fuzzer(checkpoint rdpn_train_training)
  rdpn_fuzzer(checkpoint_fields rdpn_train_training)
  target_precompile_headers(fuzz_checkpoint_fields REUSE_FROM rdpn_train_data)
  target_precompile_headers(fuzz_train_config REUSE_FROM rdpn_train_data)
  target_precompile_headers(fuzz_checkpoint REUSE_FROM rdpn_train_data)
  # Writes the checkpoint seeds of corpus/checkpoint (run once by hand; not a fuzzer).
  add_executable(rdpn_fuzz_checkpoint_seeds make_checkpoint_seeds.cc)
  target_compile_options(rdpn_fuzz_checkpoint_seeds PRIVATE ${RDPN_WARNINGS}
                                                            -fsanitize=fuzzer-no-link
                                                            ${RDPN_FUZZ_SANITIZE})
  target_link_options(rdpn_fuzz_checkpoint_seeds PRIVATE -fsanitize=address,undefined)
  target_link_libraries(rdpn_fuzz_checkpoint_seeds PRIVATE rdpn_train_training)
  target_precompile_headers(rdpn_fuzz_checkpoint_seeds REUSE_FROM rdpn_train_data)
endif()
