# rdpn_train: the RDPN trainer (LibTorch). LibTorch is found here only: render/ never sees it.
find_package(Torch REQUIRED)
find_package(Threads REQUIRED)

# Evaluation metrics, rigid fits (rigid_fit.h, fit_score.h) and result files: plain C++ (Eigen, nanoflann, OpenCV, rdpn_render), no
# LibTorch, so that they compile fast and their tests stay light.
add_library(rdpn_metrics
  metrics/accuracy.cc
  metrics/pose_error.cc
  metrics/symmetry.cc
  metrics/vsd.cc
  fit_score.cc
  rigid_fit.cc
)
target_include_directories(rdpn_metrics PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(rdpn_metrics PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_metrics PUBLIC rdpn_render)

add_library(rdpn_report
  report/bop_results.cc
  report/curve_plot.cc
  report/detections.cc
  report/pose_overlay.cc
)
target_include_directories(rdpn_report PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(rdpn_report PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_report PUBLIC rdpn_render rdpn_metrics)

option(RDPN_TRAIN_CUDA "Allow --device cuda (needs a CUDA build of LibTorch)" OFF)

add_library(rdpn_train
  augment.cc
  baseline_estimator.cc
  checkpoint.cc
  config.cc
  crop.cc
  dataset.cc
  dense_pose_fit.cc
  eval_report.cc
  evaluation.cc
  infer.cc
  loader.cc
  loss_plot.cc
  losses.cc
  net.cc
  network_estimator.cc
  object_table.cc
  optimizer.cc
  pose_encoding.cc
  resnet.cc
  rgbd_io.cc
  sample.cc
  trainer.cc
)
target_include_directories(rdpn_train PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(rdpn_train PRIVATE ${RDPN_WARNINGS})
# torch's imported include directories are /usr/include...: already system headers, so
# ${RDPN_WARNINGS} stay clean.
target_link_libraries(rdpn_train PUBLIC rdpn_render rdpn_metrics rdpn_report torch yaml-cpp PRIVATE Threads::Threads TBB::tbb)
# One precompiled <torch/torch.h>, reused by the binaries and the tests.
target_precompile_headers(rdpn_train PRIVATE <torch/torch.h>)
if(RDPN_TRAIN_CUDA)
  target_compile_definitions(rdpn_train PUBLIC RDPN_TRAIN_CUDA=1)
endif()

add_executable(rdpn-train cli/main.cc)
target_compile_options(rdpn-train PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn-train PRIVATE rdpn_train CLI11::CLI11)
target_precompile_headers(rdpn-train REUSE_FROM rdpn_train)

# Benchmarks (scripts/bench_train.sh and bench_infer.sh run them; never CTest).
add_executable(rdpn_bench_infer bench/infer_bench.cc)
target_compile_options(rdpn_bench_infer PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_infer PRIVATE rdpn_train CLI11::CLI11)
target_precompile_headers(rdpn_bench_infer REUSE_FROM rdpn_train)

add_executable(rdpn_bench_train bench/train_bench.cc)
target_compile_options(rdpn_bench_train PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_train PRIVATE rdpn_train)
target_precompile_headers(rdpn_bench_train REUSE_FROM rdpn_train)
# Metrics benchmark (scripts/bench_metrics.sh): ADD-S by k-d tree vs brute force, MSSD / MSPD.
add_executable(rdpn_bench_metrics bench/metrics_bench.cc)
target_compile_options(rdpn_bench_metrics PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_metrics PRIVATE rdpn_metrics)
