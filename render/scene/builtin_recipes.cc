#include "render/scene/builtin_recipes.h"

#include "render/util/error.h"
#include "render/util/folder_name.h"

namespace rdpn {

namespace {

void check_option(bool ok, const char* option, const std::string& expected,
                  const std::string& found) {
  if (!ok) throw_input_error(option, "", expected, found);
}

}  // namespace

Recipe flying_recipe(const FlyingRecipeOptions& options) {
  check_option(!options.models_dir.empty(), "--models", "a BOP models folder", "missing");
  check_option(options.objects.min >= 1 && options.objects.min <= options.objects.max, "--objects",
               "N or MIN:MAX with 1 <= MIN <= MAX",
               std::to_string(options.objects.min) + ":" + std::to_string(options.objects.max));
  check_option(options.views >= 1 && options.views <= 1000000, "--views", "1 .. 1000000",
               std::to_string(options.views));
  check_option(options.scenes >= 1, "--scenes", ">= 1 scene", std::to_string(options.scenes));
  check_option(options.depth_scale > 0 && options.depth_scale <= 1e6, "--depth-scale",
               "a scale in (0, 1e6]", std::to_string(options.depth_scale));
  check_option(is_plain_folder_name(options.split), "--split",
               "a folder name (letters, digits, _ - .)", "'" + options.split + "'");
  Recipe r;
  r.file = "built-in flying recipe";
  r.split = options.split;
  r.seed = options.seed;
  r.scenes = options.scenes;
  r.views = options.views;
  r.depth_scale = options.depth_scale;
  r.anchors = options.anchors;
  r.targets.models_dir = options.models_dir;
  r.targets.obj_ids = options.obj_ids;
  r.targets.per_scene = options.objects;
  r.procedural.per_scene = {0, 0};
  r.placement.mode = PlacementMode::kFlying;
  r.placement.room.enabled = false;
  r.camera.radius_mm = {550, 1000};
  r.camera.elevation_deg = {-90, 90};
  r.camera.roll_deg = {-180, 180};
  r.camera.look_at_jitter_mm = 40;
  r.camera.min_distance_mm = 200;
  r.render.pbr = false;
  r.sensor.depth_noise = false;
  return r;
}

}  // namespace rdpn
