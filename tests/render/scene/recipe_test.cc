// Scene recipes (recipe.h): defaults, paths relative to the recipe file, intrinsics presets and
// resizing, and validation errors that name the file, the key and what was expected.
#include <gtest/gtest.h>

#include <fstream>

#include "render/scene/recipe_reader.h"
#include "render/util/error.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

const char* kMinimal = "targets: {models: models}\n";

Recipe parse(const std::string& text) {
  return parse_recipe(text, "/data/recipes/r.yaml");
}

// The message of the rdpn::Error that parsing `text` throws ("" when it does not throw).
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

#define EXPECT_ERROR_MENTIONS(text, ...)                                                  \
  do {                                                                                    \
    const std::string message = error_of(text);                                           \
    EXPECT_FALSE(message.empty()) << "no error for:\n" << (text);                         \
    for (const char* part : {"/data/recipes/r.yaml", __VA_ARGS__}) {                      \
      EXPECT_NE(message.find(part), std::string::npos) << part << " not in: " << message; \
    }                                                                                     \
  } while (0)

TEST(RecipeParse, MinimalRecipeHasDefaults) {
  const Recipe r = parse(kMinimal);
  EXPECT_EQ(r.targets.models_dir, fs::path("/data/recipes/models"));  // relative to the file
  EXPECT_TRUE(r.targets.obj_ids.empty());
  EXPECT_EQ(r.split, "train_pbr");
  EXPECT_EQ(r.scenes, 1);
  EXPECT_EQ(r.placement.mode, PlacementMode::kPhysics);
  EXPECT_TRUE(r.placement.room.enabled);
  EXPECT_EQ(r.camera.intrinsics_name, "lmo");
  EXPECT_EQ(r.camera.intrinsics.width, 640);
  EXPECT_TRUE(r.render.pbr);
  EXPECT_EQ(r.render.bop_pixels, PixelConvention::kOpenCv);
  EXPECT_TRUE(r.sensor.depth_noise);
  const Recipe toolkit = parse(std::string(kMinimal) + "render: {pixel_convention: bop-toolkit}\n");
  EXPECT_EQ(toolkit.render.bop_pixels, PixelConvention::kBopToolkit);
}

TEST(RecipeParse, ReadsEverySection) {
  const Recipe r = parse(R"(
seed: 42
split: train_x
scenes: 10
views: 3
depth_scale: 1
targets: {models: /abs/models, obj_ids: [1, 5], per_scene: [1, 2]}
distractors: {models: ../other, per_scene: 2, shapes: [box, torus], shapes_per_scene: [0, 4], shape_size_mm: 50}
placement:
  mode: upright
  room: {size_mm: 3000, walls: false}
  upright: {table_height_mm: 700, min_spacing_mm: 5}
camera:
  intrinsics: {cam_K: [500, 0, 99.5, 0, 510, 79.5, 0, 0, 1], width: 200, height: 160}
  image_size: [100, 80]
  radius_mm: [400, 900]
  roll_deg: 0
materials: {roughness: [0.1, 0.2], surface_images: textures}
lights: {area: {count: 0}, point: {count: [1, 3], intensity: 2}, environment: 0.1}
render: {spp: 4, tone_map: reinhard, labels: false}
sensor:
  depth: {model: time_of_flight, axial_sigma0_mm: 2.5}
  color: {noise_sigma: [0, 3], jpeg_quality: [80, 95]}
)");
  EXPECT_EQ(r.seed, 42u);
  EXPECT_EQ(r.split, "train_x");
  EXPECT_EQ(r.scenes, 10);
  EXPECT_EQ(r.views, 3);
  EXPECT_EQ(r.targets.models_dir, fs::path("/abs/models"));
  EXPECT_EQ(r.targets.obj_ids, (std::vector<int>{1, 5}));
  EXPECT_EQ(r.targets.per_scene.max, 2);
  EXPECT_TRUE(r.has_distractor_models);
  EXPECT_EQ(r.distractor_models.models_dir, fs::path("/data/other"));
  EXPECT_EQ(r.distractor_models.per_scene.min, 2);
  EXPECT_EQ(r.procedural.shapes, (std::vector<ShapeKind>{ShapeKind::kBox, ShapeKind::kTorus}));
  EXPECT_EQ(r.procedural.size_mm.min, 50);
  EXPECT_EQ(r.placement.mode, PlacementMode::kUpright);
  EXPECT_FALSE(r.placement.room.walls);
  EXPECT_EQ(r.placement.upright.table_height_mm, 700);
  // cam_K at 200 x 160 resampled to 100 x 80 (pixel centres: (c + 0.5) / 2 - 0.5).
  EXPECT_EQ(r.camera.intrinsics_name, "custom");
  EXPECT_DOUBLE_EQ(r.camera.intrinsics.fx, 250);
  EXPECT_DOUBLE_EQ(r.camera.intrinsics.fy, 255);
  EXPECT_DOUBLE_EQ(r.camera.intrinsics.cx, 49.5);
  EXPECT_DOUBLE_EQ(r.camera.intrinsics.cy, 39.5);
  EXPECT_EQ(r.camera.intrinsics.width, 100);
  EXPECT_EQ(r.camera.roll_deg.min, 0);
  EXPECT_EQ(r.camera.roll_deg.max, 0);
  EXPECT_EQ(r.materials.surface_images, fs::path("/data/recipes/textures"));
  EXPECT_FLOAT_EQ(r.materials.ranges.roughness_hi, 0.2f);
  EXPECT_EQ(r.lights.area_count.max, 0);
  EXPECT_EQ(r.lights.point_count.max, 3);
  EXPECT_EQ(r.render.pbr_options.samples_per_pixel, 4);
  EXPECT_EQ(r.render.pbr_options.tone_map, ToneMap::kReinhard);
  EXPECT_FALSE(r.render.write_labels);
  EXPECT_TRUE(r.sensor.depth_noise);
  EXPECT_EQ(r.sensor.depth.axial_sigma0_mm, 2.5);
  EXPECT_EQ(r.sensor.depth.disparity_step_px, DepthNoiseModel::time_of_flight().disparity_step_px);
  EXPECT_EQ(r.sensor.jpeg_quality.min, 80);
}

TEST(RecipeParse, IntrinsicsPresets) {
  const Recipe ycbv = parse(std::string(kMinimal) + "camera: {intrinsics: ycbv}\n");
  EXPECT_DOUBLE_EQ(ycbv.camera.intrinsics.fx, 1066.778);
  const Recipe lm =
      parse(std::string(kMinimal) + "camera: {intrinsics: lm, image_size: [320, 240]}\n");
  EXPECT_DOUBLE_EQ(lm.camera.intrinsics.fx, Intrinsics::lmo().fx / 2);
  EXPECT_DOUBLE_EQ(lm.camera.intrinsics.cx, (Intrinsics::lmo().cx + 0.5) / 2 - 0.5);
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "camera: {intrinsics: kinect}\n",
                        "camera.intrinsics", "lmo", "kinect");
}

TEST(RecipeParse, LightSamplingKeysReachThePbrOptions) {
  const Recipe r = parse(std::string(kMinimal) +
                         "render: {spp: 16, adaptive_threshold: 0.015, adaptive_min_samples: 2, "
                         "analytic_diffuse: false, specular_mis: true, solid_angle_sampling: true, "
                         "progressive_samples: false}\n");
  const PbrOptions& o = r.render.pbr_options;
  EXPECT_EQ(o.samples_per_pixel, 16);
  EXPECT_FLOAT_EQ(o.adaptive_threshold, 0.015f);
  EXPECT_EQ(o.adaptive_min_samples, 2);
  EXPECT_FALSE(o.analytic_diffuse);
  EXPECT_TRUE(o.specular_mis);
  EXPECT_TRUE(o.solid_angle_sampling);
  EXPECT_FALSE(o.progressive_samples);
}

TEST(RecipeParse, FlyingModeSeesFromEveryDirectionWithoutARoom) {
  const Recipe r = parse(std::string(kMinimal) + "placement: {mode: flying}\n");
  EXPECT_FALSE(r.placement.room.enabled);
  EXPECT_EQ(r.camera.elevation_deg.min, -90);
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "placement: {mode: physics, room: false}\n",
                        "placement.room", "floor");
}

TEST(RecipeValidation, UnknownKeysAreErrorsNamingTheKey) {
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "veiws: 3\n", "veiws", "did you mean 'views'",
                        "line 2");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "camera: {radius: [1, 2]}\n", "camera.radius",
                        "radius_mm");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "placement: {physics: {frction: 1}}\n",
                        "placement.physics.frction", "friction");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "sensor: {depth: {axial_sigma: 1}}\n",
                        "sensor.depth.axial_sigma", "axial_sigma0_mm");
}

TEST(RecipeValidation, WrongTypesAndRangesAreErrors) {
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "views: many\n", "views", "an integer", "many");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "scenes: 0\n", "scenes", "[1, ");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "camera: {radius_mm: [900, 400]}\n",
                        "camera.radius_mm", "min <= max", "[900, 400]");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "camera: {elevation_deg: [-10, 40]}\n",
                        "camera.elevation_deg", "0 <= min");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "render: {spp: 0}\n", "render.spp");
  // A typo of a size is refused before minutes of allocation.
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "camera: {image_size: [100000, 100000]}\n",
                        "camera.image_size", "each in [1, 16384]");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "render: {shading: simple, spp: 4}\n", "render.spp",
                        "only with shading: pbr");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "render: {labels: maybe}\n", "render.labels",
                        "true or false");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "render: {adaptive_min_samples: 1}\n",
                        "render.adaptive_min_samples", "[2, ");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "render: {adaptive_threshold: 2}\n",
                        "render.adaptive_threshold", "[0, 1]");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "render: {shading: simple, specular_mis: true}\n",
                        "render.specular_mis", "only with shading: pbr");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "render: {pixel_convention: opengl}\n",
                        "render.pixel_convention", "bop-toolkit", "opengl");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "distractors: {shapes: [box, pyramid]}\n",
                        "distractors.shapes", "pyramid", "cylinder");
  EXPECT_ERROR_MENTIONS(
      std::string(kMinimal) + "placement: {mode: upright, physics: {friction: 1}}\n",
      "placement.physics", "only with mode: physics");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "placement: {mode: falling}\n", "placement.mode",
                        "physics, upright, flying");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "seed: -1\n", "seed", ">= 0");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "split: ../evil\n", "split", "folder name");
  EXPECT_ERROR_MENTIONS("targets: {models: m, obj_ids: [1, 1]}\n", "targets.obj_ids", "once");
  EXPECT_ERROR_MENTIONS("targets: {models: m, per_scene: [3, 2]}\n", "targets.per_scene");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "distractors: {per_scene: 2}\n",
                        "distractors.per_scene", "distractors.models");
  EXPECT_ERROR_MENTIONS(std::string(kMinimal) + "sensor: {depth: kinect}\n", "sensor.depth",
                        "structured_light");
  EXPECT_ERROR_MENTIONS(
      std::string(kMinimal) + "camera: {intrinsics: {fx: 500, width: 64, height: 48}}\n",
      "camera.intrinsics", "fy");
}

TEST(RecipeValidation, MissingTargetsBadYamlAndMissingFile) {
  EXPECT_ERROR_MENTIONS("views: 2\n", "targets", "missing");
  EXPECT_ERROR_MENTIONS("targets: {obj_ids: [1]}\n", "targets.models");
  EXPECT_ERROR_MENTIONS("targets: [models\n", "valid YAML");
  EXPECT_ERROR_MENTIONS("", "empty");
  EXPECT_ERROR_MENTIONS("- a\n- b\n", "a map");
  try {
    load_recipe("/no/such/recipe.yaml");
    FAIL() << "no error for a missing recipe";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("/no/such/recipe.yaml"), std::string::npos);
  }
}

TEST(RecipeShipped, EveryShippedRecipeParses) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(test::source_dir() / "scenes")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const Recipe r = load_recipe(entry.path());
    EXPECT_GE(r.scenes, 1);
    EXPECT_FALSE(r.targets.models_dir.empty());
    ++count;
  }
  EXPECT_GE(count, 4);  // lmo_pbr, tabletop, flying, small
  const Recipe lmo = load_recipe(test::source_dir() / "scenes" / "lmo_pbr.yaml");
  EXPECT_EQ(lmo.camera.intrinsics.width, 640);
  EXPECT_EQ(lmo.camera.intrinsics.height, 480);
  EXPECT_EQ(lmo.targets.per_scene.min, 8);
  EXPECT_EQ(lmo.placement.mode, PlacementMode::kPhysics);
  EXPECT_EQ(fs::weakly_canonical(lmo.targets.models_dir),
            fs::weakly_canonical(test::source_dir() / ".." / "shared" / "data" / "lmo" / "models"));
}

}  // namespace
}  // namespace rdpn
