// rdpn-render verify: checks the labels of a BOP split against its poses, cameras, depth, masks
// and models; prints the table and exits 0 when every check passes, 1 when any fails (2 for
// unusable input, from main).
#include <tbb/global_control.h>

#include <cstdio>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "render/cli/commands.h"
#include "render/cli/int_range.h"
#include "render/util/error.h"
#include "render/verify/verify.h"

namespace rdpn::cli {
namespace {

struct VerifyArgs {
  VerifyOptions verify;
  std::string scenes;
  std::filesystem::path report_dir;
  int report_images = 8;
  int threads = 0;
  std::vector<double> focal_range;
  std::string visibility = "bop19";
  std::string pixels = "opencv";
};

void parse_scene_range(const std::string& text, VerifyOptions& options) {
  std::tie(options.scene_first, options.scene_last) =
      parse_int_range(text, "--scenes", "FIRST:LAST (inclusive) or ID");
}

}  // namespace

Command add_verify_command(CLI::App& app) {
  auto args = std::make_shared<VerifyArgs>();
  CLI::App* command = app.add_subcommand(
      "verify",
      "Check that the labels of a BOP split agree with its poses, cameras, depth, masks and "
      "models (exit 0: all pass, 1: a check failed, 2: unusable input)");
  VerifyOptions& v = args->verify;
  command->add_option("--dataset", v.dataset_dir, "Dataset folder (camera.json, models/, SPLIT/)")
      ->required();
  command->add_option("--split", v.split, "Split name (e.g. train_synt, test)")->required();
  command->add_option("--models", v.models_dir, "BOP models folder (default: DATASET/models)");
  command
      ->add_option("--anchors", v.default_anchors,
                   "K when the models folder has no anchors.json (1..256)")
      ->capture_default_str();
  command->add_option("--scenes", args->scenes, "Scenes to check: FIRST:LAST (inclusive) or ID");
  command->add_option("--report", args->report_dir, "Write pictures and index.md into this folder");
  command
      ->add_option("--report-images", args->report_images,
                   "Images drawn in the report (failing ones first)")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "Worker threads (0: all cores)")
      ->capture_default_str();
  command->add_option("--max-examples", v.max_examples, "Failures listed per check")
      ->capture_default_str();
  command->add_option("--decode-tol", v.decode_tol_mm, "mm: |anchor[region-1] + residual - obj|")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command
      ->add_option("--geometry-tol", v.geometry_tol_mm,
                   "mm: |R obj + t - backproject(label depth)|")
      ->capture_default_str();
  command
      ->add_option("--depth-png-tol", v.depth_png_extra_mm,
                   "mm added to depth_scale/2 for the PNG depth (raise it for sensor noise)")
      ->capture_default_str();
  command
      ->add_option("--labels-tol", v.labels_tol_mm,
                   "mm: stored vs rendered object coordinates, residuals and depth")
      ->capture_default_str();
  command->add_option("--visib-fract-tol", v.visib_fract_tol, "stored vs recomputed visib_fract")
      ->capture_default_str();
  command
      ->add_option("--anchor-tol", v.anchor_vertex_tol_mm,
                   "mm: distance of an anchor to the nearest model vertex")
      ->capture_default_str();
  command
      ->add_option("--median-depth-tol", v.median_depth_rel_tol,
                   "|median PNG depth / median rendered depth - 1|")
      ->capture_default_str();
  command
      ->add_option("--focal-range", args->focal_range,
                   "Plausible fx and fy, px: MIN MAX (default 50 20000)")
      ->expected(2);
  command
      ->add_option("--visibility", args->visibility,
                   "The rule of mask_visib: bop19 (BOP's, against the rendered depth or the depth "
                   "PNG, per image whichever the files follow) or partition")
      ->capture_default_str();
  command
      ->add_option("--delta", v.visib_delta_mm,
                   "bop19 tolerance, mm: visible where d_model - d_measured <= delta")
      ->capture_default_str();
  command
      ->add_option("--pixel-convention", args->pixels,
                   "Pixel samples of mask/, mask_visib/, scene_gt_info.json: opencv or "
                   "bop-toolkit (as the split was written)")
      ->capture_default_str();

  return [args]() {
    VerifyOptions& options = args->verify;
    options.visibility = parse_visibility_mode(args->visibility, "--visibility");
    options.bop_pixels = parse_pixel_convention(args->pixels, "--pixel-convention");
    if (!args->scenes.empty()) parse_scene_range(args->scenes, options);
    if (args->focal_range.size() == 2) {
      options.focal_min_px = args->focal_range[0];
      options.focal_max_px = args->focal_range[1];
    }
    std::unique_ptr<tbb::global_control> limit;
    if (args->threads > 0) {
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    args->threads);
    }
    const DatasetVerifier verifier(options);
    const VerifyResult result = verifier.run();
    std::fputs(format_verify_table(result).c_str(), stdout);
    if (!args->report_dir.empty()) {
      ReportOptions report;
      report.dir = args->report_dir;
      report.max_images = args->report_images;
      const std::filesystem::path index = write_verify_report(verifier, result, report);
      std::printf("report: %s\n", index.c_str());
    }
    std::fflush(stdout);
    return result.passed() ? kExitOk : kExitCheckFailed;
  };
}

}  // namespace rdpn::cli
