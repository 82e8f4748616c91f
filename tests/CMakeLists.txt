include(GoogleTest)

# Where the shared reference data (../shared/data/lmo) lives; tests that need it skip without it.
set(RDPN_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Shared reference data folder")

add_executable(rdpn_render_tests
  render/appearance/display_byte_test.cc
  render/appearance/pbr_light_sampling_test.cc
  render/appearance/pbr_renderer_test.cc
  render/appearance/sensor_noise_test.cc
  render/cli/cli_test.cc
  render/dataset/bop_files_test.cc
  render/dataset/determinism_test.cc
  render/dataset/labels_test.cc
  render/dataset/recipe_dataset_test.cc
  render/geometry/anchors_test.cc
  render/io/bop_io_test.cc
  render/io/codec/png_deflate_test.cc
  render/io/codec/run_deflate_test.cc
  render/io/exr_header_check_test.cc
  render/io/image_io_test.cc
  render/io/label_file_test.cc
  render/models/mesh_import_test.cc
  render/models/object_db_test.cc
  render/raycast/closed_form_scenes_test.cc
  render/raycast/encodings_test.cc
  render/raycast/gt_info_test.cc
  render/raycast/lmo_conformance_test.cc
  render/raycast/only_blocks_test.cc
  render/raycast/visible_box_test.cc
  render/scene/physics_test.cc
  render/scene/recipe_test.cc
  render/test_meshes.cc
  render/test_paths.cc
  render/test_process.cc
  render/test_shell.cc
  render/test_scenes.cc
  render/util/atomic_file_test.cc
  render/util/json_io_test.cc
  render/util/parallel_jobs_test.cc
  render/util/yaml_reader_test.cc
  render/verify/verify_test.cc
)
target_compile_options(rdpn_render_tests PRIVATE ${RDPN_WARNINGS})
target_compile_definitions(rdpn_render_tests PRIVATE
  RDPN_SHARED_DIR="${RDPN_SHARED_DIR}"
  RDPN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RDPN_RENDER_BINARY="$<TARGET_FILE:rdpn-render>")
find_package(ZLIB REQUIRED)  # run_deflate_test inflates the encoder's streams with zlib
target_link_libraries(rdpn_render_tests PRIVATE rdpn_render GTest::gtest GTest::gtest_main TBB::tbb OpenEXR::OpenEXR
                      ZLIB::ZLIB)
add_dependencies(rdpn_render_tests rdpn-render)
gtest_discover_tests(rdpn_render_tests DISCOVERY_TIMEOUT 60)

# The trainer's suites (tests/train) build when train/ does.
if(TARGET rdpn_train AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/train/CMakeLists.txt)
  add_subdirectory(train)
endif()

# Benchmarks (run by scripts/bench_*.sh, never by CTest).
add_executable(rdpn_bench_labels bench/label_pass_bench.cc)
target_compile_options(rdpn_bench_labels PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_labels PRIVATE rdpn_render TBB::tbb)

add_executable(rdpn_bench_pbr bench/pbr_bench.cc bench/lmo_bench_scene.cc)
target_compile_options(rdpn_bench_pbr PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_pbr PRIVATE rdpn_render TBB::tbb)

add_executable(rdpn_bench_vs_cycles bench/vs_cycles_bench.cc bench/lmo_bench_scene.cc)
target_compile_options(rdpn_bench_vs_cycles PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_vs_cycles PRIVATE rdpn_render TBB::tbb)

add_executable(rdpn_bench_pbr_noise bench/pbr_noise_bench.cc)
target_compile_options(rdpn_bench_pbr_noise PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_pbr_noise PRIVATE rdpn_render TBB::tbb)

add_executable(rdpn_bench_scenes bench/scenes_bench.cc)
target_compile_options(rdpn_bench_scenes PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_scenes PRIVATE rdpn_render TBB::tbb)

add_executable(rdpn_bench_labels_dataset bench/labels_bench.cc)
target_compile_options(rdpn_bench_labels_dataset PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_labels_dataset PRIVATE rdpn_render TBB::tbb OpenEXR::OpenEXR)

# BOP-toolkit oracle checks (tests/oracle/README.md): the toolkit in RDPN_SHARED_DIR/vendor/bop_toolkit
# reads and reproduces the project's BOP files; each skips (77) without it or its Python modules.
# Debian's python3 (with python3-numpy, python3-vispy, ...) is preferred over one earlier on PATH.
find_program(RDPN_ORACLE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(RDPN_ORACLE_PYTHON NAMES python3)
if(RDPN_ORACLE_PYTHON)
  set(_rdpn_oracle_dir ${CMAKE_CURRENT_SOURCE_DIR}/oracle)
  set(_rdpn_oracle_args --render $<TARGET_FILE:rdpn-render> --source ${PROJECT_SOURCE_DIR}
      --shared ${RDPN_SHARED_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/oracle)
  if(TARGET rdpn-train)
    list(APPEND _rdpn_oracle_args --train $<TARGET_FILE:rdpn-train>)
  endif()
  set(_rdpn_oracle_checks
      "loaders|check_loaders.py"
      "gt_info_bop_toolkit|check_gt_info.py --convention bop-toolkit"
      "gt_info_opencv|check_gt_info.py --convention opencv"
      "visib|check_visib.py"
      "pose_errors|check_pose_errors.py"
      "results_csv|check_results_csv.py")
  foreach(_check IN LISTS _rdpn_oracle_checks)
    string(REPLACE "|" ";" _parts "${_check}")
    list(GET _parts 0 _name)
    list(GET _parts 1 _command)
    separate_arguments(_command UNIX_COMMAND "${_command}")
    list(GET _command 0 _script)
    list(REMOVE_AT _command 0)
    add_test(NAME oracle.${_name}
             COMMAND ${RDPN_ORACLE_PYTHON} ${_rdpn_oracle_dir}/${_script} ${_command} ${_rdpn_oracle_args})
    set_tests_properties(oracle.${_name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS oracle
                         ENVIRONMENT "EGL_PLATFORM=surfaceless;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
