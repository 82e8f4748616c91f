// rdpn-render labels: renders mask/, mask_visib/, scene_gt_info.json and the label files of an
// existing BOP split at its ground-truth poses (render/dataset/dataset_labels.h).
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "render/cli/commands.h"
#include "render/dataset/dataset_labels.h"
#include "render/util/error.h"
#include "render/util/folder_name.h"
#include "render/util/progress.h"

namespace rdpn::cli {
namespace {

struct LabelsArgs {
  LabelsDatasetOptions labels;
  std::string visibility = "bop19";
  std::string pixels = "opencv";
  int threads = 0;
  int label_version = static_cast<int>(kDefaultLabelFormat);
  std::string label_compression = to_string(LabelCompression::kFast);
};

}  // namespace

Command add_labels_command(CLI::App& app) {
  auto args = std::make_shared<LabelsArgs>();
  CLI::App* command = app.add_subcommand(
      "labels",
      "Render mask/, mask_visib/, scene_gt_info.json and labels/ of a BOP split at its "
      "ground-truth poses. Complete scenes are skipped, an interrupted run resumes; other "
      "existing files stop the run unless --overwrite");
  LabelsDatasetOptions& l = args->labels;
  command->add_option("--dataset", l.dataset_dir, "Dataset folder (models/, SPLIT/)")->required();
  command->add_option("--split", l.split, "Split name (e.g. test, train_pbr)")->required();
  command->add_option("--models", l.models_dir, "BOP models folder (default: DATASET/models)");
  command->add_option("--anchors", l.anchors_k, "K for models without anchors.json (1..256)")
      ->capture_default_str();
  command
      ->add_option("--visibility", args->visibility,
                   "mask_visib rule: bop19 (BOP's: against the depth PNG, or the rendered "
                   "depth where there is none) or partition (the label file's instance map)")
      ->capture_default_str();
  command
      ->add_option("--pixel-convention", args->pixels,
                   "Pixel samples of mask/, mask_visib/, scene_gt_info.json: opencv (pixel u "
                   "at u) or bop-toolkit (at u + 0.5, as bop_toolkit's renderer, so that its "
                   "calc_gt_masks.py / calc_gt_info.py give the same files)")
      ->capture_default_str();
  command
      ->add_option("--delta", l.visib_delta_mm,
                   "bop19 tolerance, mm: visible where d_model - d_measured <= delta")
      ->capture_default_str();
  command->add_flag("--overwrite", l.overwrite, "Replace existing label files of the split");
  command
      ->add_option("--label-version", args->label_version,
                   "labels/*.exr version: 4 (version 3 with the object coordinates predicted "
                   "from the depth and the pose), 3 (compact: residuals derived from obj and the "
                   "anchors, floats delta-coded, depth kept inside the objects' silhouettes), 2 "
                   "(compact, depth everywhere) or 1 (plain: every map as its own float channel)")
      ->capture_default_str();
  command
      ->add_option(
          "--label-compression", args->label_compression,
          "the compact versions' encoder: fast (runs-only deflate) or small (libdeflate, about a "
          "fifth smaller on frames with floors and walls, 2.5x the encoding time)")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "Worker threads (0: all cores)")
      ->capture_default_str();
  return [args]() {
    LabelsDatasetOptions& options = args->labels;
    options.visibility = parse_visibility_mode(args->visibility, "--visibility");
    options.bop_pixels = parse_pixel_convention(args->pixels, "--pixel-convention");
    options.label_format = parse_label_format(args->label_version, "--label-version");
    options.label_compression =
        parse_label_compression(args->label_compression, "--label-compression");
    std::unique_ptr<tbb::global_control> limit;
    if (args->threads > 0) {
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    args->threads);
    }
    // The split is a folder of the dataset: never a path out of it.
    if (!is_plain_folder_name(options.split)) {
      throw_input_error("--split", "", "a folder name of the dataset (letters, digits, _ - .)",
                        "'" + options.split + "'");
    }
    DatasetLabeler labeler(options);
    Progress progress("labels", static_cast<long>(labeler.image_count()), "images");
    const LabelsRunSummary summary = labeler.run(&progress);
    progress.finish();
    const size_t shown = std::min<size_t>(summary.notes.size(), 20);
    for (size_t i = 0; i < shown; ++i) std::printf("%s\n", summary.notes[i].c_str());
    if (summary.notes.size() > shown) {
      std::printf("... and %zu more scenes skipped or resumed\n", summary.notes.size() - shown);
    }
    std::printf(
        "labels: %lld images written in %d of %d scenes (%lld complete images resumed, %d "
        "complete scenes skipped); mask_visib: %lld bop19 (delta %g mm), %lld instance-id "
        "partition: %s\n",
        static_cast<long long>(summary.images_written), summary.scenes_written, summary.scenes,
        static_cast<long long>(summary.images_resumed), summary.scenes_skipped,
        static_cast<long long>(summary.images_bop19), options.visib_delta_mm,
        static_cast<long long>(summary.images_partition),
        (options.dataset_dir / options.split).c_str());
    return rdpn::kExitOk;
  };
}

}  // namespace rdpn::cli
