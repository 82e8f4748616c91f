#pragma once
// Scene recipes (scenes/*.yaml): the schema, everything a dataset looks like in one struct.
// recipe_reader.h reads files into it (every key validated); builtin_recipes.h makes recipes in
// code; scenes/README.md documents every key.
//
// Lengths in mm, angles in degrees in the file (radians nowhere in the file). Paths (models
// folders, texture folders) are relative to the recipe file's folder unless absolute. Every
// range key accepts either [min, max] or one number (min = max).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "render/appearance/materials.h"
#include "render/appearance/pbr_renderer.h"
#include "render/appearance/sensor_noise.h"
#include "render/geometry/camera.h"
#include "render/geometry/pixel_convention.h"
#include "render/io/label_file.h"
#include "render/scene/procedural_shapes.h"
#include "render/util/range.h"

namespace rdpn {

/// Models drawn per scene from a BOP models folder.
struct ModelSelection {
  std::filesystem::path models_dir;  // resolved (absolute or relative to the working dir)
  std::vector<int> obj_ids;          // empty: every object of the folder
  IntRange per_scene{1, 1};          // drawn without replacement (capped at the pool size)
};

struct ProceduralDistractors {
  IntRange per_scene{0, 0};
  std::vector<ShapeKind> shapes{ShapeKind::kBox, ShapeKind::kCylinder, ShapeKind::kSphere,
                                ShapeKind::kTorus, ShapeKind::kCone};
  Range size_mm{40, 150};  // largest extent
};

enum class PlacementMode { kPhysics, kUpright, kFlying };

/// Floor (z = 0) and four walls around the origin: the scene frame has z up.
struct RoomSpec {
  bool enabled = true;
  double size_mm = 4000;  // side of the square floor
  double wall_height_mm = 2000;
  bool walls = true;
};

/// Objects dropped with Bullet (physics.h) onto the floor.
struct PhysicsSpec {
  double drop_area_mm = 400;       // side of the square (centred at the origin) of start points
  Range drop_height_mm{100, 600};  // height of the start points above the floor
  double time_step_s = 1.0 / 240;  // fixed step
  double min_time_s = 1.0, max_time_s = 6.0;
  // At rest: over a window of check_interval_s every body's mean speed below both.
  double rest_linear_mm_s = 10, rest_angular_deg_s = 6;  // BlenderProc's: 1 cm, 0.1 rad per s
  double check_interval_s = 0.25;
  double friction = 0.9, restitution = 0;
  double rolling_friction_mm = 1.0, spinning_friction_mm = 1.0;
  double linear_damping = 0.6, angular_damping = 0.6;
  double margin_mm = 0.5;  // Bullet collision margin around each convex hull
  int solver_iterations = 20;
  double max_penetration_mm = 1.0;  // measured after rest; bodies beyond it are removed
};

/// Objects standing upright (object +z up) on a table top, random yaw, minimum spacing.
struct UprightSpec {
  double table_width_mm = 1200, table_depth_mm = 800, table_height_mm = 750;
  double table_thickness_mm = 30;
  bool table = true;           // false: objects stand on the floor itself
  double area_fraction = 0.8;  // objects are placed within this fraction of the table top
  double min_spacing_mm = 20;  // between the footprints (bounding circles) of two objects
};

/// Objects at random orientations in a ball in front of the cameras (no room by default).
struct FlyingSpec {
  double spacing_mm = 10;  // between bounding spheres
};

struct PlacementSpec {
  PlacementMode mode = PlacementMode::kPhysics;
  RoomSpec room;
  PhysicsSpec physics;
  UprightSpec upright;
  FlyingSpec flying;
};

/// Cameras on a shell around the scene, looking at a point near a random target.
struct CameraSpec {
  std::string intrinsics_name = "lmo";        // preset name or "custom"
  Intrinsics intrinsics = Intrinsics::lmo();  // at the final image size
  Range radius_mm{610, 1240};                 // shell radius around the look-at centre
  Range elevation_deg{5, 89};                 // above the floor plane (flying: -90..90 allowed)
  Range roll_deg{-45, 45};                    // in-plane rotation about the viewing axis
  double look_at_jitter_mm = 30;              // random offset of the point looked at
  double min_distance_mm = 300;               // nearest surface in view, and any object
  int max_attempts = 200;                     // per view, before the constraints are relaxed
};

/// Ranges of the appearance parameters of materials.h.
struct MaterialSpec {
  MaterialRanges ranges;
  std::filesystem::path surface_images;  // optional folder of floor/wall texture images
};

struct LightSpec {
  // Ceiling area lights (facing down, centred above the scene, random size and radiance).
  IntRange area_count{1, 1};
  Range area_size_mm{500, 1500};
  Range area_height_mm{1800, 2000};
  Range area_radiance{2, 6};
  // Point lights on a shell around the scene centre.
  IntRange point_count{1, 1};
  Range point_intensity{0.5, 3};
  Range point_radius_mm{1000, 1500};
  Range point_elevation_deg{5, 89};
  double color_jitter = 0.15;     // light colour = 1 + uniform(-j, j) per channel
  Range environment{0.02, 0.08};  // uniform environment radiance (grey)
};

struct RenderSpec {
  bool pbr = true;  // false: the simple shading of shading.h
  PbrOptions pbr_options;
  bool write_labels = true;                                      // labels/{im_id:06d}.exr
  LabelFormat label_format = kDefaultLabelFormat;                // their version (label_file.h)
  LabelCompression label_compression = LabelCompression::kFast;  // version 2's encoder
  // Pixel samples of mask/, mask_visib/ and scene_gt_info.json (geometry/pixel_convention.h).
  PixelConvention bop_pixels = PixelConvention::kOpenCv;
};

/// Sensor effects (sensor_noise.h), applied per frame; depth noise goes to depth/ only, the
/// label file keeps the clean depth.
struct SensorSpec {
  bool depth_noise = true;
  DepthNoiseModel depth = DepthNoiseModel::structured_light();
  Range color_noise_sigma{0, 0};
  Range shot_noise{0, 0};
  Range blur_sigma_px{0, 0};
  IntRange jpeg_quality{0, 0};  // 0: no JPEG round trip
};

struct Recipe {
  std::filesystem::path file;  // the recipe file (error messages name it)
  std::string split = "train_pbr";
  uint64_t seed = 0;
  int scenes = 1;  // scene ids 0 .. scenes - 1
  int views = 1;   // images per scene
  double depth_scale = 0.1;
  int anchors = 0;  // K; 0: anchors.json's, or 32 for folders without one (given: must agree)
  ModelSelection targets;
  bool has_distractor_models = false;
  ModelSelection distractor_models;
  ProceduralDistractors procedural;
  PlacementSpec placement;
  CameraSpec camera;
  MaterialSpec materials;
  LightSpec lights;
  RenderSpec render;
  SensorSpec sensor;
};

}  // namespace rdpn
