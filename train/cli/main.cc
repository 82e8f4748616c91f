// rdpn-train: the RDPN trainer's command line.
//   rdpn-train fit --config FILE [--set section.key=value ...] [--resume] [--stop-after N]
//                  [--device cpu|cuda] [--out DIR] [--nproc N]
//     data-parallel: --nproc N local workers, or torchrun's RANK, WORLD_SIZE, MASTER_ADDR, ...
//   rdpn-train eval --checkpoint CKPT | --baseline SPLIT... --dataset DIR --split NAME
//                   [--detections FILE [--all-detections]] [--models DIR]
//                   [--metrics-models DIR] [--pose head|fit|lsf] [--icp] [--out DIR] ...
//   rdpn-train infer --checkpoint CKPT --rgb FILE --depth FILE --camera FILE --boxes FILE
//                    [--depth-scale S] [--out DIR] [--pose head|fit|lsf] [--icp]
//   rdpn-train presets      parameter counts and FLOPs of the network presets
// Errors (rdpn::Error) are printed as they are and give exit status 1.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "render/util/error.h"
#include "train/cli/local_workers.h"
#include "train/estimate/baseline_estimator.h"
#include "train/estimate/network_estimator.h"
#include "train/eval/eval_report.h"
#include "train/eval/evaluation.h"
#include "train/eval/infer.h"
#include "train/model/net.h"
#include "train/model/omp_wait_policy.h"
#include "train/model/torch_threads.h"
#include "train/training/config.h"
#include "train/training/trainer.h"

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
  options.world = rdpn::train::world_from_environment();
  const auto result = rdpn::train::fit(config, options);
  if (!options.world.is_root()) return rdpn::kExitOk;  // rank 0 reports
  if (options.world.distributed()) {
    std::printf(
        "data-parallel: %.1f %% of the time in the collectives (gradient all-reduce, "
        "buffers, losses)\n",
        100.0 * result.collective_share);
  }
  std::printf(
      "trained steps %lld..%lld: %.2f samples/s (%d process%s), %.1f %% of the time "
      "waiting for data\n",
      static_cast<long long>(result.first_step), static_cast<long long>(result.last_step),
      result.samples_per_second, options.world.world_size,
      options.world.world_size == 1 ? "" : "es", 100.0 * result.data_wait_share);
  if (!result.total_losses.empty())
    std::printf("total loss: first %.5f, last %.5f\n", result.total_losses.front(),
                result.total_losses.back());
  std::printf("checkpoint: %s\n", result.checkpoint.string().c_str());
  return rdpn::kExitOk;
}

struct EvalArgs {
  std::string checkpoint, dataset, split, detections, models, metrics_models, out = "eval";
  std::vector<std::string> baseline_splits;
  std::vector<int> obj_ids;
  bool all_detections = false, no_vsd = false, quiet = false;
  int threads = 2, batch = 8, max_images = 0, overlays = 8;
  double visib_min = 0.1;
  std::string device = "cpu";
  std::string precision = "fp32";
  rdpn::train::DenseFitOptions dense_fit;
  std::string pose = "head";
  std::string head_maps = "decoder";
};

int run_eval(const EvalArgs& a) {
  rdpn::train::EvalOptions options;
  options.split = std::filesystem::path(a.dataset) / a.split;
  options.models = a.metrics_models.empty() ? a.models : a.metrics_models;
  options.detections = a.detections;
  options.top1 = !a.all_detections;
  options.visib_fract_min = a.visib_min;
  options.max_images = a.max_images;
  options.vsd = !a.no_vsd;
  options.overlay_images = a.overlays;
  options.progress = !a.quiet;
  std::unique_ptr<rdpn::train::PoseEstimator> estimator;
  if (!a.baseline_splits.empty()) {
    rdpn::train::set_torch_threads(a.threads, 1);
    estimator = std::make_unique<rdpn::train::BaselineEstimator>(a.baseline_splits, a.obj_ids);
  } else {
    rdpn::train::NetworkEstimatorOptions net_options;
    net_options.checkpoint = a.checkpoint;
    net_options.models = a.models;
    net_options.threads = a.threads;
    net_options.batch_size = a.batch;
    net_options.device = a.device;
    net_options.precision = a.precision;
    net_options.dense_fit = a.dense_fit;
    net_options.dense_fit.source = rdpn::train::parse_pose_source(a.pose, "--pose");
    net_options.head_on_exact_maps = a.head_maps == "exact";
    if (net_options.head_on_exact_maps && !a.detections.empty())
      rdpn::throw_input_error("", "--head-maps", "ground-truth boxes with exact (no --detections)",
                              "--detections " + a.detections);
    estimator = std::make_unique<rdpn::train::NetworkEstimator>(net_options);
  }
  const rdpn::train::EvalResult result = rdpn::train::evaluate(*estimator, options);
  rdpn::train::write_eval_report(a.out, result);
  std::printf("%s", rdpn::train::metrics_markdown(rdpn::train::summarise(result)).c_str());
  std::printf("report: %s/index.md\n", a.out.c_str());
  return rdpn::kExitOk;
}

int run_infer(const std::string& checkpoint, const rdpn::train::InferOptions& options, int threads,
              const std::string& precision, const rdpn::train::DenseFitOptions& dense_fit,
              const std::string& pose) {
  rdpn::train::NetworkEstimatorOptions net_options;
  net_options.checkpoint = checkpoint;
  net_options.threads = threads;
  net_options.precision = precision;
  net_options.dense_fit = dense_fit;
  net_options.dense_fit.source = rdpn::train::parse_pose_source(pose, "--pose");
  rdpn::train::NetworkEstimator estimator(net_options);
  const auto results = rdpn::train::infer(estimator, options);
  for (const auto& r : results)
    std::printf("obj %d: t = (%.1f, %.1f, %.1f) mm, score %.3f, %.1f ms\n", r.obj_id,
                r.cam_from_obj.t_mm.x(), r.cam_from_obj.t_mm.y(), r.cam_from_obj.t_mm.z(), r.score,
                1000 * r.time_s);
  std::printf("poses: %s, overlay: %s\n", (options.out / "poses.json").c_str(),
              (options.out / "overlay.png").c_str());
  return rdpn::kExitOk;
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
  return rdpn::kExitOk;
}

// --precision, the same for eval and infer.
void add_precision_option(CLI::App* app, std::string& precision) {
  app->add_option("--precision", precision,
                  "the network's arithmetic: fp32 (default) or bf16 (CPU autocast: about 1.5x "
                  "faster on CPUs with AVX-512 BF16, outputs within about 1 % of fp32's)")
      ->check(CLI::IsMember({"fp32", "bf16"}));
}

// --pose, --icp and the depth fit's settings, the same for eval and infer.
void add_pose_options(CLI::App* app, std::string& pose, rdpn::train::DenseFitOptions& fit) {
  app->add_option("--pose", pose,
                  "head: the network's pose head (default); fit: RANSAC 3D-3D fit of the "
                  "predicted object coordinates to the depth in the predicted mask; lsf: the "
                  "official RDPN code's pose, one least-squares fit over the mask > 0.5");
  app->add_flag("--icp", fit.icp,
                "refine the pose by ICP of the model against the depth in the mask");
  app->add_option("--fit-inlier", fit.inlier_fraction,
                  "fit: RANSAC inlier distance / model diameter (default 0.15)");
  app->add_option("--fit-iterations", fit.ransac.iterations,
                  "fit: RANSAC minimal sets tried (default 1000)");
  app->add_option("--fit-hypotheses", fit.ransac.hypotheses,
                  "fit + icp: distinct RANSAC hypotheses refined by ICP (default 48)");
  app->add_option("--fit-mask", fit.mask_threshold,
                  "fit, icp: a pixel is the object's where the mask probability is over this "
                  "(default 0.5), or over --fit-mask-relative x the crop's highest probability "
                  "where that is lower");
  app->add_option("--fit-mask-relative", fit.mask_relative,
                  "fit, icp: see --fit-mask (default 0.5; 0: the fixed threshold only)");
  app->add_option("--icp-starts", fit.spread_starts,
                  "icp: also start from N rotations spread over SO(3) (default 64)");
  app->add_option("--icp-finalists", fit.finalists,
                  "icp: screened poses refined by the full ICP (default 3)");
  app->add_option(
      "--icp-colour", fit.colour_tolerance,
      "icp: a depth point counts for a pose when its colour matches the model's "
      "within this in every channel (0-1, times a brightness gain; 0: depth only; default "
      "0.2)");
}

}  // namespace

int main(int argc, char** argv) {
  rdpn::train::ensure_passive_omp_wait(argv);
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
  int nproc = 1;
  fit->add_option("--nproc", nproc,
                  "data-parallel workers on this machine (torchrun's environment for each; the "
                  "batch is split over them; set train.threads per worker)")
      ->check(CLI::Range(1, 256));

  EvalArgs eval_args;
  CLI::App* eval =
      app.add_subcommand("eval", "evaluate a checkpoint (or the baseline) on a BOP split");
  auto* source =
      eval->add_option("--checkpoint", eval_args.checkpoint, "checkpoint.pt of rdpn-train fit");
  eval->add_option("--baseline", eval_args.baseline_splits,
                   "evaluate the trivial baseline instead, with the mean rotations of these "
                   "training splits (DATASET/SPLIT, repeatable)")
      ->excludes(source);
  eval->add_option("--obj-ids", eval_args.obj_ids, "baseline: only these objects");
  eval->add_option("--dataset", eval_args.dataset, "BOP dataset folder")->required();
  eval->add_option("--split", eval_args.split, "split inside it (test_pbr, test, ...)")->required();
  eval->add_option("--detections", eval_args.detections, "BOP detections JSON (default: GT boxes)");
  eval->add_flag("--all-detections", eval_args.all_detections,
                 "every detection, not the top-1 per object");
  eval->add_option("--models", eval_args.models,
                   "models folder of the network and the metrics (default: DATASET/models)");
  eval->add_option("--metrics-models", eval_args.metrics_models,
                   "models for the metrics only, e.g. BOP's models_eval (default: --models)");
  eval->add_option("--out", eval_args.out, "output folder (default eval)");
  eval->add_option("--max-images", eval_args.max_images, "only the first N images");
  eval->add_option("--visib-min", eval_args.visib_min, "targets: visib_fract >= this (default 0.1)")
      ->check(CLI::Range(0.0, 1.0));
  eval->add_flag("--no-vsd", eval_args.no_vsd, "skip VSD (two renders per target)");
  eval->add_option("--overlays", eval_args.overlays, "images drawn with outlines (default 8)");
  eval->add_option("--threads", eval_args.threads, "LibTorch threads (default 2)")
      ->check(CLI::Range(1, 4096));
  eval->add_option("--batch", eval_args.batch, "crops per forward pass (default 8)")
      ->check(CLI::Range(1, 4096));
  eval->add_option("--device", eval_args.device, "cpu or cuda");
  add_precision_option(eval, eval_args.precision);
  eval->add_flag("--quiet", eval_args.quiet, "no progress bar");
  add_pose_options(eval, eval_args.pose, eval_args.dense_fit);
  eval->add_option("--head-maps", eval_args.head_maps,
                   "what the pose head reads: decoder (its maps, default) or exact (a diagnostic: "
                   "the maps of the ground truth, rendered; separates the head's error from the "
                   "decoder's)")
      ->check(CLI::IsMember({"decoder", "exact"}));

  rdpn::train::InferOptions infer_options;
  std::string infer_checkpoint;
  int infer_threads = 2;
  CLI::App* infer = app.add_subcommand("infer", "poses of boxed objects in one RGB-D image");
  infer->add_option("--checkpoint", infer_checkpoint, "checkpoint.pt")->required();
  infer->add_option("--rgb", infer_options.rgb, "colour image (PNG/JPG)")->required();
  infer->add_option("--depth", infer_options.depth, "depth PNG (uint16)")->required();
  infer->add_option("--camera", infer_options.camera, "BOP camera.json")->required();
  infer->add_option("--boxes", infer_options.boxes, "JSON list of {obj_id, bbox, score}")
      ->required();
  infer->add_option("--depth-scale", infer_options.depth_scale,
                    "mm per depth unit (overrides the camera file)");
  infer->add_option("--out", infer_options.out, "output folder (default infer)");
  infer->add_option("--threads", infer_threads, "LibTorch threads (default 2)")
      ->check(CLI::Range(1, 4096));
  std::string infer_precision = "fp32";
  add_precision_option(infer, infer_precision);
  std::string infer_pose = "head";
  rdpn::train::DenseFitOptions infer_fit;
  add_pose_options(infer, infer_pose, infer_fit);

  CLI::App* presets = app.add_subcommand("presets", "parameters and FLOPs of the presets");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error) == 0 ? rdpn::kExitOk : rdpn::kExitBadInput;  // --help is no error
  }
  try {
    if (fit->parsed() && nproc > 1) {
      // The same command without --nproc, once per worker.
      std::vector<std::string> arguments;
      for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--nproc") {
          ++i;
          continue;
        }
        if (a.rfind("--nproc=", 0) == 0) continue;
        arguments.push_back(a);
      }
      return rdpn::train::run_local_workers(nproc, arguments);
    }
    if (fit->parsed()) return run_fit(config_file, sets, resume, stop_after, device, out);
    if (eval->parsed()) {
      if (eval_args.checkpoint.empty() && eval_args.baseline_splits.empty())
        throw rdpn::Error("eval: give --checkpoint FILE or --baseline SPLIT");
      return run_eval(eval_args);
    }
    if (infer->parsed())
      return run_infer(infer_checkpoint, infer_options, infer_threads, infer_precision, infer_fit,
                       infer_pose);
    if (presets->parsed()) return run_presets();
  } catch (...) {
    return rdpn::report_current_exception("rdpn-train");
  }
  return rdpn::kExitBadInput;
}
