// rdpn-train: the RDPN trainer's command line.
//   rdpn-train fit --config FILE [--set section.key=value ...] [--resume] [--stop-after N]
//                  [--device cpu|cuda] [--out DIR]
//   rdpn-train presets      parameter counts and FLOPs of the network presets
// Errors (rdpn::Error) are printed as they are and give exit status 1.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "render/error.h"
#include "train/config.h"
#include "train/net.h"
#include "train/trainer.h"

namespace {

using rdpn::train::NetOptions;

int run_fit(const std::string& config_file, std::vector<std::string> sets, bool resume,
            long long stop_after, const std::string& device, const std::string& out) {
  if (!device.empty()) sets.push_back("train.device=" + device);
  if (!out.empty()) sets.push_back("train.out=" + out);
  const rdpn::train::TrainConfig config = rdpn::train::load_config(config_file, sets);
  rdpn::train::FitOptions options;
  options.resume = resume;
  options.stop_after = stop_after;
  const auto result = rdpn::train::fit(config, options);
  std::printf("trained steps %lld..%lld: %.2f samples/s, %.1f %% of the time waiting for data\n",
              static_cast<long long>(result.first_step), static_cast<long long>(result.last_step),
              result.samples_per_second, 100.0 * result.data_wait_share);
  if (!result.total_losses.empty())
    std::printf("total loss: first %.5f, last %.5f\n", result.total_losses.front(),
                result.total_losses.back());
  std::printf("checkpoint: %s\n", result.checkpoint.string().c_str());
  return EXIT_SUCCESS;
}

int run_presets() {
  rdpn::train::set_torch_threads(2, 1);
  std::printf("| preset | input | backbone | K | parameters | forward GFLOPs / sample |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const char* name : {"paper", "cpu", "tiny"}) {
    const NetOptions options = NetOptions::preset(name);
    rdpn::train::RdpnNet net(options);
    std::printf("| %s | %d | ResNet-%d (width %d) | %d | %.2f M | %.2f |\n", name,
                options.input_size, options.backbone_depth, options.backbone_width, options.anchors,
                rdpn::train::parameter_count(net) / 1e6, rdpn::train::forward_flops(net) / 1e9);
  }
  return EXIT_SUCCESS;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rdpn-train: train RDPN (LibTorch) on BOP splits with RDPN labels"};
  app.require_subcommand(1);
  std::string config_file, device, out;
  std::vector<std::string> sets;
  bool resume = false;
  long long stop_after = -1;
  CLI::App* fit = app.add_subcommand("fit", "train from a YAML configuration");
  fit->add_option("--config", config_file, "YAML configuration (train/configs/*.yaml)")->required();
  fit->add_option("--set", sets, "override a key: section.key=value (YAML value), repeatable");
  fit->add_flag("--resume", resume, "continue from the run folder's checkpoint.pt");
  fit->add_option("--stop-after", stop_after, "stop after N steps of this run (with a checkpoint)");
  fit->add_option("--device", device, "cpu or cuda (same as --set train.device=...)");
  fit->add_option("--out", out, "run folder (same as --set train.out=...)");
  CLI::App* presets = app.add_subcommand("presets", "parameters and FLOPs of the presets");
  CLI11_PARSE(app, argc, argv);
  try {
    if (fit->parsed()) return run_fit(config_file, sets, resume, stop_after, device, out);
    if (presets->parsed()) return run_presets();
  } catch (const rdpn::Error& e) {
    std::fprintf(stderr, "rdpn-train: %s\n", e.what());
    return EXIT_FAILURE;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rdpn-train: internal error: %s\n", e.what());
    return EXIT_FAILURE;
  }
  return EXIT_FAILURE;
}
