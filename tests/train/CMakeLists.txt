# The trainer's suites. Tiny configurations only: the whole suite runs in a few minutes on 2 cores.
# Metrics and result files: no LibTorch, a light binary of its own.
add_executable(rdpn_eval_tests
  fit/fit_score_test.cc
  fit/rigid_fit_test.cc
  metrics/metrics_test.cc
  report/report_test.cc
  ../render/test_meshes.cc
  ../render/test_paths.cc
)
target_compile_options(rdpn_eval_tests PRIVATE ${RDPN_WARNINGS})
target_compile_definitions(rdpn_eval_tests PRIVATE
  RDPN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RDPN_SHARED_DIR="${RDPN_SHARED_DIR}"
  RDPN_RENDER_BINARY="$<TARGET_FILE:rdpn-render>")
target_link_libraries(rdpn_eval_tests PRIVATE rdpn_train_report rdpn_train_fit GTest::gtest GTest::gtest_main)
gtest_discover_tests(rdpn_eval_tests DISCOVERY_TIMEOUT 60)

# LibTorch's imported targets are directory-scoped: find them here too.
find_package(Torch REQUIRED)

add_executable(rdpn_train_tests
  data/geometry_test.cc
  estimate/dense_pose_fit_test.cc
  eval/eval_test.cc
  model/net_test.cc
  model/precision_test.cc
  training/checkpoint_test.cc
  training/distributed_test.cc
  training/head_phase_test.cc
  training/losses_test.cc
  training/optimizer_test.cc
  training/resumed_fit.cc
  training/trainer_test.cc
  test_data.cc
  ../render/test_shell.cc
)
target_compile_options(rdpn_train_tests PRIVATE ${RDPN_WARNINGS})
target_compile_definitions(rdpn_train_tests PRIVATE
  RDPN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RDPN_RENDER_BINARY="$<TARGET_FILE:rdpn-render>"
  RDPN_TRAIN_BINARY="$<TARGET_FILE:rdpn-train>")
target_link_libraries(rdpn_train_tests PRIVATE rdpn_train GTest::gtest GTest::gtest_main)
target_precompile_headers(rdpn_train_tests REUSE_FROM rdpn_train_data)
add_dependencies(rdpn_train_tests rdpn-render rdpn-train)
gtest_discover_tests(rdpn_train_tests DISCOVERY_TIMEOUT 120)
