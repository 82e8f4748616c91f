include(GoogleTest)

# Where the shared reference data (../shared/data/lmo) lives; tests that need it skip without it.
set(RDPN_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Shared reference data folder")

add_executable(rdpn_render_tests
  render/anchors_test.cc
  render/bop_io_test.cc
  render/cli_test.cc
  render/closed_form_scenes_test.cc
  render/determinism_test.cc
  render/encodings_test.cc
  render/gt_info_test.cc
  render/image_io_test.cc
  render/json_io_test.cc
  render/labels_test.cc
  render/label_file_test.cc
  render/lmo_conformance_test.cc
  render/mesh_import_test.cc
  render/object_db_test.cc
  render/pbr_renderer_test.cc
  render/physics_test.cc
  render/recipe_dataset_test.cc
  render/recipe_test.cc
  render/run_deflate_test.cc
  render/sensor_noise_test.cc
  render/test_meshes.cc
  render/test_paths.cc
  render/test_scenes.cc
  render/util/yaml_reader_test.cc
  render/verify_test.cc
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

add_executable(rdpn_bench_pbr bench/pbr_bench.cc)
target_compile_options(rdpn_bench_pbr PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_pbr PRIVATE rdpn_render TBB::tbb)

add_executable(rdpn_bench_scenes bench/scenes_bench.cc)
target_compile_options(rdpn_bench_scenes PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_scenes PRIVATE rdpn_render TBB::tbb)

add_executable(rdpn_bench_labels_dataset bench/labels_bench.cc)
target_compile_options(rdpn_bench_labels_dataset PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_labels_dataset PRIVATE rdpn_render TBB::tbb OpenEXR::OpenEXR)
