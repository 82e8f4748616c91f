# rdpn_train: the RDPN trainer, one static library per folder (layers, bottom up; each may
# include only the folders it DEPENDS on, directly or through them). LibTorch is found here only:
# render/ never sees it.
find_package(Torch REQUIRED)
find_package(Threads REQUIRED)
option(RDPN_TRAIN_CUDA "Allow --device cuda (needs a CUDA build of LibTorch)" OFF)

# Plain C++ (Eigen, nanoflann, OpenCV, rdpn_render), no LibTorch: they compile fast and their
# tests stay light.
# metrics: pose errors (ADD, ADD-S, MSSD, MSPD, VSD), symmetries, accuracy curves.
rdpn_layer(train/metrics rdpn_train_metrics
  SOURCES metrics/accuracy.cc metrics/pose_error.cc metrics/symmetry.cc metrics/vsd.cc
  DEPENDS render/raycast)
# fit: rigid fits of point correspondences (RANSAC, ICP) and the depth score that ranks them.
rdpn_layer(train/fit rdpn_train_fit
  SOURCES fit/fit_score.cc fit/rigid_fit.cc
  DEPENDS train/metrics)
# report: BOP result files, detections, curve plots, pose overlays.
rdpn_layer(train/report rdpn_train_report
  SOURCES report/bop_results.cc report/curve_plot.cc report/detections.cc report/pose_overlay.cc
  DEPENDS train/metrics)

# LibTorch from here up. One precompiled <torch/torch.h> (on train/data), reused by the others.
# data: one training example (crop, K_crop, maps, targets), its augmentation, the object table,
# pose encodings (allocentric 6D, SITE), RGB-D reading.
rdpn_layer(train/data rdpn_train_data
  SOURCES data/augment.cc data/crop.cc data/object_table.cc data/pose_encoding.cc
          data/rgbd_io.cc data/sample.cc
  DEPENDS render/raycast
  LINK torch)
target_precompile_headers(rdpn_train_data PRIVATE <torch/torch.h>)
if(RDPN_TRAIN_CUDA)
  target_compile_definitions(rdpn_train_data PUBLIC RDPN_TRAIN_CUDA=1)
endif()
# model: the network (ResNet encoder, xyz fusion, decoder, pose head), its options, FLOPs,
# LibTorch threads.
rdpn_layer(train/model rdpn_train_model
  SOURCES model/net.cc model/precision.cc model/resnet.cc model/torch_threads.cc
  DEPENDS train/data)
# training: configuration, dataset index, loader, losses, optimiser, trainer, checkpoints.
rdpn_layer(train/training rdpn_train_training
  SOURCES training/checkpoint.cc training/config.cc training/dataset.cc training/head_maps.cc
          training/loader.cc training/loss_plot.cc training/losses.cc training/optimizer.cc
          training/distributed.cc training/tensor_checksum.cc training/trainer.cc
  DEPENDS train/model render/appearance
  LINK yaml-cpp
  PRIVATE_LINK Threads::Threads TBB::tbb)
# estimate: pose estimators (the network and its decoding, the depth fit, the baseline).
rdpn_layer(train/estimate rdpn_train_estimate
  SOURCES estimate/baseline_estimator.cc estimate/dense_pose_fit.cc
          estimate/network_estimator.cc
  DEPENDS train/training train/fit
  PRIVATE_LINK TBB::tbb)
# eval: evaluation on a BOP split, its report, inference on RGB-D images.
rdpn_layer(train/eval rdpn_train_eval
  SOURCES eval/eval_report.cc eval/evaluation.cc eval/infer.cc
  DEPENDS train/estimate train/report)
foreach(layer model training estimate eval)
  target_precompile_headers(rdpn_train_${layer} REUSE_FROM rdpn_train_data)
endforeach()

# The whole trainer library.
add_library(rdpn_train INTERFACE)
target_link_libraries(rdpn_train INTERFACE rdpn_train_eval)

# cli and bench: the rdpn-train binary and the benchmarks (scripts/bench_*.sh; never CTest).
rdpn_layer(train/cli rdpn_train_cli CHECK cli/main.cc cli/local_workers.cc DEPENDS train/eval)
add_executable(rdpn-train cli/main.cc cli/local_workers.cc)
target_compile_options(rdpn-train PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn-train PRIVATE rdpn_train_cli CLI11::CLI11)
target_precompile_headers(rdpn-train REUSE_FROM rdpn_train_data)

rdpn_layer(train/bench rdpn_train_bench
  CHECK bench/infer_bench.cc bench/metrics_bench.cc bench/train_bench.cc
  DEPENDS train/eval)
add_executable(rdpn_bench_infer bench/infer_bench.cc)
target_compile_options(rdpn_bench_infer PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_infer PRIVATE rdpn_train_bench CLI11::CLI11)
target_precompile_headers(rdpn_bench_infer REUSE_FROM rdpn_train_data)

add_executable(rdpn_bench_train bench/train_bench.cc)
target_compile_options(rdpn_bench_train PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_train PRIVATE rdpn_train_bench)
target_precompile_headers(rdpn_bench_train REUSE_FROM rdpn_train_data)

# Metrics benchmark (scripts/bench_metrics.sh): ADD-S by k-d tree vs brute force, MSSD / MSPD.
add_executable(rdpn_bench_metrics bench/metrics_bench.cc)
target_compile_options(rdpn_bench_metrics PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_bench_metrics PRIVATE rdpn_train_metrics)
