// rdpn-render scenes: renders a BOP split of flying scenes with exact labels.
#include <tbb/global_control.h>

#include <cstdio>
#include <memory>

#include "render/cli/commands.h"
#include "render/error.h"
#include "render/flying_dataset.h"
#include "render/progress.h"

namespace rdpn::cli {
namespace {

struct ScenesArgs {
  FlyingDatasetOptions dataset;
  std::string objects = "3:6";
  int threads = 0;
};

void parse_objects_range(const std::string& text, FlyingSceneOptions& scene) {
  int lo = 0, hi = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d:%d%c", &lo, &hi, &tail) == 2) {
  } else if (std::sscanf(text.c_str(), "%d%c", &lo, &tail) == 1) {
    hi = lo;
  } else {
    throw_input_error("--objects", "", "N or MIN:MAX", text);
  }
  scene.objects_min = lo;
  scene.objects_max = hi;
}

}  // namespace

Command add_scenes_command(CLI::App& app) {
  auto args = std::make_shared<ScenesArgs>();
  CLI::App* command = app.add_subcommand(
      "scenes", "Render N scenes x M views of objects at random, non-intersecting poses");
  FlyingDatasetOptions& d = args->dataset;
  command->add_option("--models", d.models_dir, "BOP models folder")->required();
  command->add_option("--out", d.dataset_dir, "Dataset folder (camera.json, SPLIT/)")->required();
  command->add_option("--split", d.split, "Split name")->capture_default_str();
  command->add_option("--scenes", d.scene_count, "Number of scenes")->capture_default_str();
  command->add_option("--first-scene", d.first_scene, "Id of the first scene")
      ->capture_default_str();
  command->add_option("--views", d.scene.views, "Views per scene")->capture_default_str();
  command->add_option("--objects", args->objects, "Objects per scene: N or MIN:MAX")
      ->capture_default_str();
  command->add_option("--obj-ids", d.scene.obj_ids, "Objects to use (default: all)");
  command->add_option("--seed", d.seed, "Master seed")->capture_default_str();
  command->add_option("--depth-scale", d.depth_scale, "depth_mm = PNG value * depth_scale")
      ->capture_default_str();
  command->add_option("--anchors", d.anchors_k, "K for models without anchors.json (1..256)")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "Worker threads (0: all cores)")
      ->capture_default_str();
  return [args]() {
    parse_objects_range(args->objects, args->dataset.scene);
    std::unique_ptr<tbb::global_control> limit;
    if (args->threads > 0) {
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    args->threads);
    }
    const FlyingDatasetOptions& options = args->dataset;
    Progress progress("scenes", static_cast<long>(options.scene_count) * options.scene.views,
                      "images");
    const DatasetRunSummary summary = render_flying_dataset(options, &progress);
    progress.finish();
    std::printf("rendered %d scenes (%d images), skipped %d complete scenes: %s\n",
                summary.scenes_rendered, summary.images, summary.scenes_skipped,
                (options.dataset_dir / options.split).c_str());
    return 0;
  };
}

}  // namespace rdpn::cli
