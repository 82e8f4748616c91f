// Inference time of a checkpoint through NetworkEstimator (crop making, network, pose decoding):
// per object crop (one box per call) and per frame (8 boxes in one batch), with the achieved
// GFLOP/s against a bare 3x3 convolution measured in the same run (the floor of what the
// machine gives right now).
//   rdpn_bench_infer --checkpoint CKPT --dataset DIR --split NAME [--threads 2] [--rounds 5]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "render/io/bop_io.h"
#include "render/util/error.h"
#include "train/data/rgbd_io.h"
#include "train/estimate/network_estimator.h"
#include "train/model/net.h"
#include "train/model/omp_wait_policy.h"

namespace {
using namespace rdpn;
using namespace rdpn::train;
using Clock = std::chrono::steady_clock;

double bare_conv_gflops() {
  torch::NoGradGuard no_grad;
  auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(256, 256, 3).padding(1).bias(false));
  const auto x = torch::randn({8, 256, 32, 32});
  conv->forward(x);
  const int rounds = 5;
  const auto start = Clock::now();
  for (int i = 0; i < rounds; ++i) conv->forward(x);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return 2.0 * 8 * 256 * 256 * 9.0 * 32 * 32 * rounds / seconds / 1e9;
}

}  // namespace

int main(int argc, char** argv) {
  rdpn::train::ensure_passive_omp_wait(argv);
  CLI::App app{"rdpn_bench_infer: inference time per crop and per frame"};
  std::string checkpoint, dataset, split;
  int threads = 2, rounds = 5;
  app.add_option("--checkpoint", checkpoint)->required();
  app.add_option("--dataset", dataset)->required();
  app.add_option("--split", split)->required();
  app.add_option("--threads", threads);
  app.add_option("--rounds", rounds);
  CLI11_PARSE(app, argc, argv);
  try {
    NetworkEstimatorOptions options;
    options.checkpoint = checkpoint;
    options.models = std::filesystem::path(dataset) / "models";
    options.threads = threads;
    NetworkEstimator estimator(options);
    const int n = estimator.config().model.input_size;

    // The first image of the split; 8 requests over its objects (repeated when it has fewer).
    const std::filesystem::path split_dir = std::filesystem::path(dataset) / split;
    ScenePaths scene;
    scene.dir = split_dir / zero_padded6(list_scene_ids(split_dir).at(0));
    const SceneGt gt = read_scene_gt(scene.scene_gt());
    const ImageCamera camera_json =
        read_camera_json(std::filesystem::path(dataset) / "camera.json");
    const SceneCamera cameras = read_scene_camera(
        scene.scene_camera(), camera_json.intrinsics.width, camera_json.intrinsics.height);
    const int im_id = gt.begin()->first;
    const RgbdImage image = read_bop_rgbd(scene, im_id, cameras.at(im_id));
    const SceneGtInfo info = read_scene_gt_info(scene.scene_gt_info());
    std::vector<PoseRequest> requests;
    for (size_t i = 0; requests.size() < 8; ++i) {
      const size_t g = i % gt.at(im_id).size();
      const auto& b = info.at(im_id)[g].bbox_visib;
      if (b[2] <= 0 && i > 64) break;
      const auto& known = estimator.obj_ids();
      if (b[2] <= 0 || !std::count(known.begin(), known.end(), gt.at(im_id)[g].obj_id)) continue;
      requests.push_back(
          {gt.at(im_id)[g].obj_id, {double(b[0]), double(b[1]), double(b[2]), double(b[3])}, 1});
    }
    RdpnNet net(estimator.config().model);
    const double gflop_per_crop = forward_flops(net) / 1e9;
    const double floor_gflops = bare_conv_gflops();
    estimator.estimate(image, {requests[0]});  // warm-up
    auto start = Clock::now();
    for (int r = 0; r < rounds; ++r) estimator.estimate(image, {requests[0]});
    const double per_crop = std::chrono::duration<double>(Clock::now() - start).count() / rounds;
    estimator.estimate(image, requests);
    start = Clock::now();
    for (int r = 0; r < rounds; ++r) estimator.estimate(image, requests);
    const double per_frame = std::chrono::duration<double>(Clock::now() - start).count() / rounds;

    std::printf("checkpoint %s: input %d, ResNet-%d, K %d, %.2f GFLOP per crop, %d threads\n",
                checkpoint.c_str(), n, estimator.config().model.backbone_depth,
                estimator.config().model.anchors, gflop_per_crop, threads);
    std::printf("image %dx%d, %zu boxes per frame, %d rounds\n", image.k.width, image.k.height,
                requests.size(), rounds);
    std::printf("bare 3x3 conv 256->256 at 32x32, batch 8: %.1f GFLOP/s (the floor, same run)\n",
                floor_gflops);
    std::printf("per crop  (1 box):   %8.1f ms  %6.1f GFLOP/s  %.2f of the floor\n",
                1000 * per_crop, gflop_per_crop / per_crop,
                gflop_per_crop / per_crop / floor_gflops);
    std::printf(
        "per frame (%zu boxes): %8.1f ms  %6.1f GFLOP/s  %.2f of the floor  (%.1f ms per object)\n",
        requests.size(), 1000 * per_frame, requests.size() * gflop_per_crop / per_frame,
        requests.size() * gflop_per_crop / per_frame / floor_gflops,
        1000 * per_frame / requests.size());
    std::printf(
        "paper: 20 ms per frame on an RTX 3090 (its network, GPU); this frame: %.1fx that\n",
        per_frame / 0.020);
  } catch (const rdpn::Error& e) {
    std::fprintf(stderr, "rdpn_bench_infer: %s\n", e.what());
    return 1;
  }
  return 0;
}
