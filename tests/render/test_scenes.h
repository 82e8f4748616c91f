#pragma once
// Random poses for label tests, without a models folder on disk: objects at random,
// non-intersecting poses in a cluster, seen by several cameras from random directions around it
// (the renderer's scenes come from recipes, render/dataset/recipe_dataset.h). A scene is a fixed
// set of placed objects; its views are cameras looking at them, as in BOP. Every random choice
// comes from Rng(seed, scene_id), so any scene can be made alone, in any order, on any machine.
#include <cstdint>
#include <vector>

#include "render/geometry/camera.h"
#include "render/geometry/pose.h"
#include "render/io/bop_io.h"
#include "render/models/object_db.h"

namespace rdpn::test {

struct FlyingSceneOptions {
  std::vector<int> obj_ids;  // candidates; empty = every object of the database
  int objects_min = 3;       // objects per scene, drawn without replacement from obj_ids
  int objects_max = 6;
  int views = 4;                 // camera views per scene
  double distance_min_mm = 550;  // camera distance from the cluster centre
  double distance_max_mm = 1000;
  double look_jitter_mm = 40;  // random offset of the point the camera looks at
};

struct SampledScene {
  std::vector<int> obj_ids;          // one per placed object
  std::vector<Pose> world_from_obj;  // its pose in the scene (world) frame, mm
  std::vector<Pose> cam_from_world;  // one per view

  /// Ground truth of view `view`: cam_from_obj = cam_from_world * world_from_obj.
  std::vector<GtInstance> ground_truth(int view) const;
};

/// Ground truth of object `obj_id` unrotated, at (x, y, z) mm in the camera frame.
GtInstance instance_at(int obj_id, double x, double y, double z);

/// Radius (mm) of a sphere around the bbox centre that contains every vertex of the model.
double bounding_radius_mm(const ModelInfo& info);

SampledScene sample_flying_scene(const ObjectDb& db, const FlyingSceneOptions& options,
                                 uint64_t seed, int scene_id);

}  // namespace rdpn::test
