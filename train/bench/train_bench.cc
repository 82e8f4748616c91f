// Training and inference throughput of the network presets on random tensors, the achieved
// GFLOP/s against a bare 3x3 convolution measured in the same run, and (with a BOP split) the
// share of step time `fit` spends waiting for data with the real loader.
//   rdpn_bench_train [--split DATASET/SPLIT] [--threads 2] [--batch 8] [--steps 3]
//                    [--presets cpu,paper] [--fit-steps 20] [--channels-last 0|1]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "train/model/net.h"
#include "train/model/omp_wait_policy.h"
#include "train/model/torch_threads.h"
#include "train/training/config.h"
#include "train/training/losses.h"
#include "train/training/optimizer.h"
#include "train/training/trainer.h"

namespace {
using namespace rdpn::train;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// GFLOP/s of a bare 3x3 convolution, c -> c channels at s x s, batch b (forward).
bool g_channels_last = false;

torch::Tensor layout(const torch::Tensor& t) {
  return g_channels_last && t.dim() == 4 ? t.contiguous(torch::MemoryFormat::ChannelsLast) : t;
}

double bare_conv_gflops(int b, int c, int s) {
  torch::NoGradGuard no_grad;
  auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(c, c, 3).padding(1).bias(false));
  conv->weight.set_data(layout(conv->weight.detach()));
  const auto x = layout(torch::randn({b, c, s, s}));
  conv->forward(x);
  const int rounds = 5;
  const auto start = Clock::now();
  for (int i = 0; i < rounds; ++i) conv->forward(x);
  const double flops = 2.0 * b * c * c * 9.0 * s * s * rounds;
  return flops / seconds_since(start) / 1e9;
}

struct Synthetic {
  NetInput input;
  LossTargets targets;
  ObjectTable objects;
};

Synthetic synthetic_batch(const NetOptions& o, int batch) {
  Synthetic s;
  s.input = zero_input(o, batch);
  s.input.rgb.uniform_();
  s.input.xyz_fuse.uniform_();
  s.input.xyz_out.uniform_();
  s.input.uv.uniform_();
  s.input.anchors.uniform_(-0.5, 0.5);
  s.input.rgb = layout(s.input.rgb);
  s.input.xyz_fuse = layout(s.input.xyz_fuse);
  const int64_t m = o.output_size();
  s.targets.mask = (torch::rand({batch, 1, m, m}) > 0.5).to(torch::kFloat32);
  s.targets.region = torch::randint(0, o.anchors + 1, {batch, m, m}, torch::kInt64);
  s.targets.coord = torch::rand({batch, 3, m, m}) - 0.5;
  s.targets.rot_allo = torch::eye(3).repeat({batch, 1, 1});
  s.targets.site = torch::rand({batch, 3});
  s.targets.obj_row = torch::zeros({batch}, torch::kInt64);
  s.objects.points = torch::randn({1, 3000, 3}) * 0.3;
  s.objects.symmetries = torch::eye(3).view({1, 1, 3, 3});
  return s;
}

void bench_preset(const std::string& name, int batch, int steps, double conv_gflops) {
  const NetOptions o = NetOptions::preset(name);
  torch::manual_seed(0);
  RdpnNet net(o);
  const double fwd_flops = forward_flops(net);
  const Synthetic data = synthetic_batch(o, batch);
  if (g_channels_last) {
    torch::NoGradGuard no_grad;
    for (auto& p : net->parameters()) p.set_data(layout(p.detach()));
  }
  Optimizer optimizer(net->parameters(), OptimizerOptions{});
  net->train();
  const auto train_step = [&] {
    optimizer.zero_grad();
    const auto terms = rdpn_losses(net->forward(data.input), data.targets, data.objects, {});
    terms.total.backward();
    optimizer.step(1e-4);
  };
  // Warm-up: the first steps allocate and create the kernels' primitives.
  for (int i = 0; i < 2; ++i) train_step();
  auto start = Clock::now();
  for (int i = 0; i < steps; ++i) train_step();
  const double train_rate = steps * batch / seconds_since(start);
  net->eval();
  double infer_rate = 0;
  {
    torch::NoGradGuard no_grad;
    net->forward(data.input);
    start = Clock::now();
    for (int i = 0; i < steps; ++i) net->forward(data.input);
    infer_rate = steps * batch / seconds_since(start);
  }
  // Training costs about 3 forward passes (forward + backward to inputs and to weights).
  const double train_gflops = 3 * fwd_flops * train_rate / 1e9;
  const double infer_gflops = fwd_flops * infer_rate / 1e9;
  std::printf("| %s | %.1f | %.2f | %.1f (%.0f %%) | %.2f | %.1f (%.0f %%) |\n", name.c_str(),
              fwd_flops / 1e9, train_rate, train_gflops, 100 * train_gflops / conv_gflops,
              infer_rate, infer_gflops, 100 * infer_gflops / conv_gflops);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  rdpn::train::ensure_passive_omp_wait(argv);
  std::string split, presets = "cpu,paper";
  int threads = 2, batch = 8, steps = 3, fit_steps = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--split")
      split = value;
    else if (key == "--threads")
      threads = std::atoi(value.c_str());
    else if (key == "--batch")
      batch = std::atoi(value.c_str());
    else if (key == "--steps")
      steps = std::atoi(value.c_str());
    else if (key == "--presets")
      presets = value;
    else if (key == "--fit-steps")
      fit_steps = std::atoi(value.c_str());
    else if (key == "--channels-last")
      g_channels_last = value == "1";
    else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      return EXIT_FAILURE;
    }
  }
  set_torch_threads(threads, 1);
  const double conv = bare_conv_gflops(batch, 256, 64);
  std::printf("threads %d, batch %d, oneDNN %s; bare 3x3 conv 256->256 at 64x64: %.1f GFLOP/s\n\n",
              threads, batch, at::hasMKLDNN() ? "yes" : "no", conv);
  std::printf(
      "| preset | forward GFLOPs/sample | train samples/s | train GFLOP/s (of conv) | infer "
      "samples/s | infer GFLOP/s (of conv) |\n|---|---|---|---|---|---|\n");
  std::stringstream list(presets);
  std::string name;
  while (std::getline(list, name, ',')) bench_preset(name, batch, steps, conv);

  if (!split.empty()) {
    // The real training loop (loader threads, augmentation, losses, Ranger) on the cpu preset.
    const auto out = std::filesystem::temp_directory_path() / "rdpn-bench-train-fit";
    std::filesystem::remove_all(out);
    std::ostringstream yaml;
    yaml << "data: {splits: [" << split << "]}\nmodel: {preset: cpu}\n"
         << "train: {steps: " << fit_steps << ", batch_size: " << batch << ", threads: " << threads
         << ", loader_threads: 2, prefetch: 4, log_every: 5, checkpoint_every: 100000, out: "
         << out.string() << "}\n";
    const TrainConfig config = parse_config(yaml.str(), "bench");
    FitOptions options;
    options.progress = false;
    const FitResult result = fit(config, options);
    std::printf(
        "\nfit (cpu preset, real data from %s, %d steps, loader threads 2): %.2f samples/s, "
        "%.1f %% of the step time waiting for data\n",
        split.c_str(), fit_steps, result.samples_per_second, 100 * result.data_wait_share);
    std::filesystem::remove_all(out);
  }
  return EXIT_SUCCESS;
}
