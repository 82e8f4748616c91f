// rdpn-render scenes: renders a BOP split with exact labels from a scene recipe, either a file
// (--recipe scenes/*.yaml: physics drops, tabletop, flying; PBR images, sensor noise) or the
// built-in flying recipe driven by options (--models, --scenes N, --views M). Both go through
// the one recipe pipeline (render/dataset/recipe_dataset.h).
#include <tbb/global_control.h>

#include <cstdio>
#include <memory>
#include <tuple>
#include <utility>

#include "render/cli/commands.h"
#include "render/cli/int_range.h"
#include "render/dataset/recipe_dataset.h"
#include "render/scene/builtin_recipes.h"
#include "render/scene/recipe_reader.h"
#include "render/util/error.h"
#include "render/util/folder_name.h"
#include "render/util/progress.h"

namespace rdpn::cli {
namespace {

struct ScenesArgs {
  FlyingRecipeOptions flying;  // the built-in recipe's knobs (--models and the flying flags)
  std::filesystem::path dataset_dir;
  std::filesystem::path recipe;
  std::string scenes;  // flying: a count; recipe: FIRST:LAST (inclusive) or ID
  std::string shard;   // I/N
  std::string objects = "3:6";
  int first_scene = 0;  // flying: id of the first scene
  int threads = 0;
  std::string pixels;  // --pixel-convention (empty: the recipe's)
};

void parse_scene_range(const std::string& text, RecipeRunOptions& run) {
  std::tie(run.first_scene, run.last_scene) =
      parse_int_range(text, "--scenes", "FIRST:LAST (inclusive scene ids) or ID");
}

void parse_shard(const std::string& text, RecipeRunOptions& run) {
  int index = 0, count = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d/%d%c", &index, &count, &tail) != 2 || count < 1 || index < 0 ||
      index >= count) {
    throw_input_error("--shard", "", "I/N with 0 <= I < N", text);
  }
  run.shard_index = index;
  run.shard_count = count;
}

// Renders the scenes `run` selects of `recipe` and prints what was done.
int render(Recipe recipe, const RecipeRunOptions& run, const ScenesArgs& args) {
  if (!args.pixels.empty()) {
    recipe.render.bop_pixels = parse_pixel_convention(args.pixels, "--pixel-convention");
  }
  const std::vector<int> scene_ids = select_scenes(recipe, run);
  Progress progress("scenes", static_cast<long>(scene_ids.size()) * recipe.views, "images");
  const DatasetRunSummary summary = render_recipe_dataset(recipe, run, &progress);
  progress.finish();
  std::printf("rendered %d scenes (%d images), skipped %d complete scenes: %s\n",
              summary.scenes_rendered, summary.images, summary.scenes_skipped,
              (run.dataset_dir / recipe.split).c_str());
  if (summary.scenes_busy > 0) {
    std::printf(
        "left %d scenes that another run is rendering into the same folder (their .lock-* "
        "files are held); run again when it is done\n",
        summary.scenes_busy);
  }
  return rdpn::kExitOk;
}

int run_recipe(const ScenesArgs& args, const CLI::App& command) {
  for (const char* flying_only :
       {"--views", "--objects", "--obj-ids", "--first-scene", "--depth-scale", "--anchors"}) {
    if (command.count(flying_only) > 0) {
      throw_input_error(flying_only, "", "no such option with --recipe (the recipe says it)",
                        "given");
    }
  }
  Recipe recipe = load_recipe(args.recipe);
  if (command.count("--seed") > 0) recipe.seed = args.flying.seed;
  if (command.count("--split") > 0) {
    if (!is_plain_folder_name(args.flying.split)) {
      throw_input_error("--split", "", "a folder name (letters, digits, _ - .)",
                        "'" + args.flying.split + "'");
    }
    recipe.split = args.flying.split;
  }
  if (command.count("--models") > 0) recipe.targets.models_dir = args.flying.models_dir;
  RecipeRunOptions run;
  run.dataset_dir = args.dataset_dir;
  if (!args.scenes.empty()) parse_scene_range(args.scenes, run);
  if (!args.shard.empty()) parse_shard(args.shard, run);
  return render(std::move(recipe), run, args);
}

// The built-in flying recipe: scenes FIRST .. FIRST + N - 1 of it.
int run_flying(ScenesArgs& args) {
  FlyingRecipeOptions& options = args.flying;
  if (options.models_dir.empty()) {
    throw_input_error("--models", "", "a BOP models folder (or --recipe FILE)", "missing");
  }
  int count = 2;
  if (!args.scenes.empty()) {
    char tail = 0;
    if (std::sscanf(args.scenes.c_str(), "%d%c", &count, &tail) != 1 || count < 1) {
      throw_input_error("--scenes", "", "a number of scenes >= 1 (ranges need --recipe)",
                        args.scenes);
    }
  }
  if (args.first_scene < 0) {
    throw_input_error("--first-scene", "", "a scene id >= 0", std::to_string(args.first_scene));
  }
  std::tie(options.objects.min, options.objects.max) =
      parse_int_range(args.objects, "--objects", "N or MIN:MAX");
  options.scenes = args.first_scene + count;
  RecipeRunOptions run;
  run.dataset_dir = args.dataset_dir;
  run.first_scene = args.first_scene;
  run.last_scene = options.scenes - 1;
  if (!args.shard.empty()) parse_shard(args.shard, run);
  return render(flying_recipe(options), run, args);
}

}  // namespace

Command add_scenes_command(CLI::App& app) {
  auto args = std::make_shared<ScenesArgs>();
  CLI::App* command = app.add_subcommand(
      "scenes",
      "Render a BOP split from a scene recipe (--recipe), or N flying scenes x M views of "
      "objects at random, non-intersecting poses (--models)");
  FlyingRecipeOptions& d = args->flying;
  command->add_option("--recipe", args->recipe, "Scene recipe (scenes/*.yaml)");
  command->add_option("--models", d.models_dir,
                      "BOP models folder (flying scenes; with --recipe: replaces targets.models)");
  command->add_option("--out", args->dataset_dir, "Dataset folder (camera.json, models/, SPLIT/)")
      ->required();
  command->add_option("--split", d.split, "Split name (default: the recipe's, or train_synt)");
  command->add_option("--scenes", args->scenes,
                      "Flying: number of scenes (default 2). Recipe: scene ids FIRST:LAST "
                      "(inclusive) or ID (default: all of the recipe)");
  command->add_option("--shard", args->shard,
                      "Render shard I of N (I/N, contiguous blocks of the scenes)");
  command->add_option("--first-scene", args->first_scene, "Flying: id of the first scene")
      ->capture_default_str();
  command->add_option("--views", d.views, "Flying: views per scene")->capture_default_str();
  command->add_option("--objects", args->objects, "Flying: objects per scene, N or MIN:MAX")
      ->capture_default_str();
  command->add_option("--obj-ids", d.obj_ids, "Flying: objects to use (default: all)");
  command->add_option("--seed", d.seed, "Master seed (overrides the recipe's)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command->add_option("--depth-scale", d.depth_scale, "Flying: depth_mm = PNG value * depth_scale")
      ->capture_default_str();
  command
      ->add_option("--anchors", d.anchors,
                   "Flying: K (0: the models folder's anchors.json, or 32 without one; "
                   "given, it must agree with anchors.json)")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "Worker threads (0: all cores)")
      ->capture_default_str();
  command->add_option("--pixel-convention", args->pixels,
                      "Pixel samples of mask/, mask_visib/, scene_gt_info.json: opencv (pixel u "
                      "at u, the default) or bop-toolkit (at u + 0.5, as bop_toolkit's renderer); "
                      "overrides the recipe's render.pixel_convention");
  return [args, command]() {
    std::unique_ptr<tbb::global_control> limit;
    if (args->threads > 0) {
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    args->threads);
    }
    return args->recipe.empty() ? run_flying(*args) : run_recipe(*args, *command);
  };
}

}  // namespace rdpn::cli
