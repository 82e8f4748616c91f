#pragma once
// Renders the scenes of a recipe (recipe.h) into a BOP split: for each scene, targets and
// distractors are drawn, placed (placement.h: physics drops, upright on a table, flying), given
// materials (materials.h) and lights, seen by cameras on a shell (camera_sampler.h); each view
// gets the exact label pass (label_renderer.h), a PBR image (pbr_renderer.h) and sensor noise
// (sensor_noise.h: noisy depth PNG; the label file keeps the clean depth).
//
// Every random choice of a scene comes from generators seeded by (recipe seed, scene id), and
// per-pixel randomness from hashes of (seed, scene, view, pixel): a scene's files depend on
// nothing else, so any subset of scenes (--scenes, --shard) gives the same bytes on any machine,
// thread count or resume point, and shards merge by copying scene folders. Scenes are written to
// a temporary folder renamed when complete (dataset_writer.h); complete scenes are skipped.
#include <filesystem>
#include <memory>
#include <vector>

#include "render/appearance/materials.h"
#include "render/appearance/pbr_renderer.h"
#include "render/dataset/dataset_writer.h"
#include "render/models/object_db.h"
#include "render/scene/placement.h"
#include "render/scene/recipe.h"

namespace rdpn {

class Progress;

struct RecipeRunOptions {
  std::filesystem::path dataset_dir;  // DATASET: camera.json, models/, SPLIT/ are written
  int first_scene = 0;                // scene ids [first_scene, last_scene], inclusive
  int last_scene = -1;                // -1: the recipe's last scene
  int shard_index = 0;                // contiguous block shard_index of shard_count
  int shard_count = 1;
};

/// The scene ids a run renders, ascending. Throws rdpn::Error for a bad range or shard.
std::vector<int> select_scenes(const Recipe& recipe, const RecipeRunOptions& options);

/// A non-ground-truth body or surface of a scene: a registered extra mesh placed in the world.
struct SceneExtra {
  int mesh = 0;  // LabelRenderer extra handle
  Pose world_from_obj;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Material material;
};

/// Lights in the world frame (mm; z up, the floor at z = 0), converted to each camera by
/// lighting_in_camera() when a view is rendered.
struct SceneLights {
  struct Area {
    Eigen::Vector3d centre_world_mm, normal_world;  // normal: the emitting side, unit
    double width_mm = 0, height_mm = 0;
    Eigen::Vector3f radiance;
  };
  struct Point {
    Eigen::Vector3d position_world_mm;
    float intensity = 1;
    Eigen::Vector3f color = Eigen::Vector3f::Ones();
  };
  std::vector<Area> area;
  std::vector<Point> point;
  Eigen::Vector3f environment{0.05f, 0.05f, 0.05f};
};

/// Everything random about one scene.
struct RecipeScene {
  int scene_id = 0;
  std::vector<int> obj_ids;          // targets kept in the scene (scene_gt.json order)
  std::vector<Pose> world_from_obj;  // their poses
  std::vector<Material> materials;   // their materials
  std::vector<SceneExtra> extras;    // surfaces, then distractors
  SceneLights lights;
  std::vector<Pose> cam_from_world;  // one per view
  ScenePlacement placement;          // placement diagnostics (all bodies, targets first)

  std::vector<GtInstance> ground_truth(int view) const;
  std::vector<ExtraInstance> extra_instances(int view) const;
};

/// The models, meshes and renderers of a recipe, loaded once; renders scenes of it.
/// Thread-safe after construction (scenes may be sampled and rendered concurrently).
class RecipeRenderer {
 public:
  explicit RecipeRenderer(Recipe recipe);
  ~RecipeRenderer();

  RecipeScene sample_scene(int scene_id) const;
  /// Labels, PBR image, sensor noise: everything written for one view.
  FrameRecord render_view(const RecipeScene& scene, int view) const;
  /// The view's PBR image (CV_8UC3 BGR, before sensor effects) under `options` instead of the
  /// recipe's; `primary_hits` as PbrRenderer::render (the view's label pass hits, or null).
  /// What render_view draws with the recipe's options (the noise benchmark's entry point).
  /// `seed_salt` != 0 draws other samples (a reference independent of the view's image).
  cv::Mat render_pbr(const RecipeScene& scene, int view, const PbrOptions& options,
                     const std::vector<RayHit>* primary_hits = nullptr,
                     uint64_t seed_salt = 0) const;
  /// The label pass alone (what a labels-only frame costs: the benchmark's reference).
  RenderedFrame render_labels(const RecipeScene& scene, int view) const;
  /// Samples and renders scene `scene_id` into split_dir/{scene_id:06d} (temporary folder first).
  void render_scene(const std::filesystem::path& split_dir, int scene_id,
                    Progress* progress = nullptr) const;

  const Recipe& recipe() const { return recipe_; }
  const ObjectDb& targets() const { return *targets_; }
  const LabelRenderer& labels() const { return *labels_; }

 private:
  // The steps of sample_scene, in the order they draw from their seed streams.
  struct Contents;  // what is in the scene (targets, distractor models, shapes)
  struct Bodies;    // their hulls, targets first
  Contents draw_contents(int scene_id) const;
  Bodies hulls_of(const Contents& contents) const;
  void add_bodies(const Contents& contents, const Bodies& bodies, RecipeScene& scene) const;
  /// Views of the scene; the first `targets` bodies are the targets the cameras look at.
  std::vector<Pose> sample_views(const Bodies& bodies, size_t targets,
                                 const RecipeScene& scene) const;

  Recipe recipe_;
  std::unique_ptr<ObjectDb> targets_;
  std::unique_ptr<ObjectDb> distractors_;
  std::vector<int> target_pool_, distractor_pool_;
  std::unique_ptr<LabelRenderer> labels_;
  std::unique_ptr<PbrRenderer> pbr_;
  std::map<int, ConvexHull> target_hulls_, distractor_hulls_;
  std::map<int, CollisionHull> target_collisions_, distractor_collisions_;
  std::vector<CollisionHull> shape_collisions_;  // unit collision hull per ShapeKind
  std::map<int, int> distractor_mesh_;           // obj_id -> extra handle
  std::vector<ConvexHull> shape_hulls_;          // unit hull per ShapeKind
  std::vector<int> shape_mesh_;                  // extra handle per ShapeKind
  int quad_mesh_ = -1, box_mesh_ = -1;
  std::vector<std::shared_ptr<const TextureImage>> surface_images_;
};

/// Renders the selected scenes of a recipe (parallel over scenes, each scene's physics in one
/// thread) and writes DATASET/camera.json and DATASET/models/ (the targets; when missing).
struct DatasetRunSummary {
  int scenes_rendered = 0;
  int scenes_skipped = 0;  // already complete
  int scenes_busy = 0;     // being rendered by another run (its lock was held): not touched
  int images = 0;          // images rendered by this run
};

DatasetRunSummary render_recipe_dataset(const Recipe& recipe, const RecipeRunOptions& options,
                                        Progress* progress = nullptr);

}  // namespace rdpn
