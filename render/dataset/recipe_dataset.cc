#include "render/dataset/recipe_dataset.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "render/appearance/sensor_noise.h"
#include "render/appearance/shading.h"
#include "render/scene/camera_presets.h"
#include "render/scene/camera_sampler.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/file_lock.h"
#include "render/util/parallel_jobs.h"
#include "render/util/progress.h"
#include "render/util/random.h"
#include "render/util/seeds.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

TriangleMesh unit_quad() {
  TriangleMesh mesh;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      mesh.vertices_mm.emplace_back(i - 0.5f, j - 0.5f, 0.f);
      mesh.normals.emplace_back(0.f, 0.f, 1.f);
    }
  }
  mesh.faces = {{0, 1, 3}, {0, 3, 2}};
  return mesh;
}

std::vector<Eigen::Vector3d> mesh_points(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> points;
  points.reserve(mesh.vertices_mm.size());
  for (const Eigen::Vector3f& v : mesh.vertices_mm) points.push_back(v.cast<double>());
  return points;
}

std::vector<int> model_pool(const ObjectDb& db, const ModelSelection& selection,
                            const std::string& file, const std::string& key) {
  if (selection.obj_ids.empty()) return db.ids();
  for (int id : selection.obj_ids) {
    if (!db.contains(id)) {
      throw_input_error(file, key, "ids of objects in " + selection.models_dir.string(),
                        std::to_string(id));
    }
  }
  return selection.obj_ids;
}

// Draws between per_scene.min and per_scene.max ids without replacement (partial Fisher-Yates).
std::vector<int> draw_ids(std::vector<int> pool, const IntRange& per_scene, Rng& rng) {
  const int hi = std::min<int>(per_scene.max, static_cast<int>(pool.size()));
  const int count = rng.uniform_int(std::min(per_scene.min, hi), hi);
  for (int i = 0; i < count; ++i) {
    std::swap(pool[i], pool[rng.uniform_int(i, static_cast<int>(pool.size()) - 1)]);
  }
  pool.resize(std::max(0, count));
  return pool;
}

Eigen::Vector3f light_color(double jitter, Rng& rng) {
  Eigen::Vector3f color;
  for (int c = 0; c < 3; ++c) color(c) = static_cast<float>(1 + rng.uniform(-jitter, jitter));
  return color;
}

SceneLights sample_lights(const LightSpec& spec, const Eigen::Vector3d& centre, Rng& rng) {
  constexpr double kDeg = M_PI / 180;
  SceneLights lights;
  const int areas = rng.uniform_int(spec.area_count.min, spec.area_count.max);
  for (int i = 0; i < areas; ++i) {
    SceneLights::Area area;
    area.width_mm = rng.uniform(spec.area_size_mm.min, spec.area_size_mm.max);
    area.height_mm = rng.uniform(spec.area_size_mm.min, spec.area_size_mm.max);
    const double x = rng.uniform(-300, 300), y = rng.uniform(-300, 300);
    area.centre_world_mm =
        Eigen::Vector3d(centre.x() + x, centre.y() + y,
                        rng.uniform(spec.area_height_mm.min, spec.area_height_mm.max));
    area.normal_world = -Eigen::Vector3d::UnitZ();  // a ceiling panel shining down
    const double radiance = rng.uniform(spec.area_radiance.min, spec.area_radiance.max);
    area.radiance = light_color(spec.color_jitter, rng) * static_cast<float>(radiance);
    lights.area.push_back(area);
  }
  const int points = rng.uniform_int(spec.point_count.min, spec.point_count.max);
  for (int i = 0; i < points; ++i) {
    SceneLights::Point light;
    const double radius = rng.uniform(spec.point_radius_mm.min, spec.point_radius_mm.max);
    const double elevation =
        rng.uniform(spec.point_elevation_deg.min, spec.point_elevation_deg.max) * kDeg;
    const double azimuth = rng.uniform(0, 2 * M_PI);
    light.position_world_mm =
        centre + radius * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                          std::cos(elevation) * std::sin(azimuth),
                                          std::sin(elevation));
    light.intensity =
        static_cast<float>(rng.uniform(spec.point_intensity.min, spec.point_intensity.max));
    light.color = light_color(spec.color_jitter, rng);
    lights.point.push_back(light);
  }
  lights.environment = Eigen::Vector3f::Constant(
      static_cast<float>(rng.uniform(spec.environment.min, spec.environment.max)));
  return lights;
}

Lighting lighting_in_camera(const SceneLights& lights, const Pose& cam_from_world) {
  Lighting lighting;
  for (const SceneLights::Area& area : lights.area) {
    lighting.area_lights.push_back(AreaLight::facing(cam_from_world.apply(area.centre_world_mm),
                                                     cam_from_world.R * area.normal_world,
                                                     area.width_mm, area.height_mm, area.radiance));
  }
  for (const SceneLights::Point& light : lights.point) {
    PointLight in_camera;
    in_camera.position_cam_mm = cam_from_world.apply(light.position_world_mm);
    in_camera.intensity = light.intensity;
    in_camera.color = light.color;
    lighting.point_lights.push_back(in_camera);
  }
  lighting.environment = lights.environment;
  return lighting;
}

// A models folder named by a recipe key: errors name the recipe and the key too.
ObjectDb load_models(const fs::path& dir, int anchors, const std::string& file,
                     const std::string& key) {
  try {
    return ObjectDb::load(dir, anchors);
  } catch (const Error& error) {
    throw Error(file + ": " + key + ": " + error.what());
  }
}

// Hulls and collision hulls of the models `ids` of `db`, in parallel (once per run).
void build_hulls(const ObjectDb& db, const std::vector<int>& ids, const fs::path& models_dir,
                 std::map<int, ConvexHull>& hulls, std::map<int, CollisionHull>& collisions) {
  std::vector<ConvexHull> hull(ids.size());
  std::vector<CollisionHull> collision(ids.size());
  tbb::parallel_for(size_t{0}, ids.size(), [&](size_t i) {
    hull[i] = convex_hull(mesh_points(db.at(ids[i]).mesh),
                          (models_dir / model_file_name(ids[i])).string());
    collision[i] = collision_hull(hull[i]);
  });
  for (size_t i = 0; i < ids.size(); ++i) {
    hulls[ids[i]] = std::move(hull[i]);
    collisions[ids[i]] = std::move(collision[i]);
  }
}

// A coarse label-free trace of the frame: the camera z of the nearest surface in view.
double nearest_in_view(const LabelRenderer& renderer, const Intrinsics& camera,
                       const std::vector<GtInstance>& gt,
                       const std::vector<ExtraInstance>& extras) {
  const Intrinsics coarse =
      resize_intrinsics(camera, std::max(16, camera.width / 8), std::max(12, camera.height / 8));
  const std::vector<RayHit> hits = renderer.trace_primary(coarse, gt, TraceMode::kPacket16, extras);
  double nearest = 1e300;
  for (const RayHit& hit : hits) {
    if (hit.hit()) nearest = std::min(nearest, static_cast<double>(hit.depth_mm));
  }
  return nearest;
}

}  // namespace

std::vector<int> select_scenes(const Recipe& recipe, const RecipeRunOptions& options) {
  const int last = options.last_scene < 0 ? recipe.scenes - 1 : options.last_scene;
  if (options.first_scene < 0 || last < options.first_scene || last >= recipe.scenes) {
    throw_input_error(
        recipe.file.string(), "--scenes",
        "FIRST:LAST with 0 <= FIRST <= LAST < scenes (" + std::to_string(recipe.scenes) + ")",
        std::to_string(options.first_scene) + ":" + std::to_string(last));
  }
  if (options.shard_count < 1 || options.shard_index < 0 ||
      options.shard_index >= options.shard_count) {
    throw_input_error(
        "--shard", "", "I/N with 0 <= I < N",
        std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count));
  }
  // Contiguous blocks: shard i of N gets [first + floor(i n / N), first + floor((i + 1) n / N)).
  const long long n = last - options.first_scene + 1;
  const long long begin = options.first_scene + n * options.shard_index / options.shard_count;
  const long long end = options.first_scene + n * (options.shard_index + 1) / options.shard_count;
  std::vector<int> ids;
  for (long long id = begin; id < end; ++id) ids.push_back(static_cast<int>(id));
  return ids;
}

std::vector<GtInstance> RecipeScene::ground_truth(int view) const {
  std::vector<GtInstance> gt;
  for (size_t i = 0; i < obj_ids.size(); ++i) {
    gt.push_back({obj_ids[i], cam_from_world[view] * world_from_obj[i]});
  }
  return gt;
}

std::vector<ExtraInstance> RecipeScene::extra_instances(int view) const {
  std::vector<ExtraInstance> instances;
  for (const SceneExtra& extra : extras) {
    instances.push_back({extra.mesh, cam_from_world[view] * extra.world_from_obj, extra.scale});
  }
  return instances;
}

RecipeRenderer::RecipeRenderer(Recipe recipe) : recipe_(std::move(recipe)) {
  const std::string file = recipe_.file.string();
  const int anchors = recipe_.anchors > 0 ? recipe_.anchors : kDefaultAnchors;
  targets_ = std::make_unique<ObjectDb>(
      load_models(recipe_.targets.models_dir, anchors, file, "targets.models"));
  if (recipe_.anchors > 0) require_anchor_count(*targets_, recipe_.anchors, file + ": anchors");
  target_pool_ = model_pool(*targets_, recipe_.targets, file, "targets.obj_ids");
  if (target_pool_.empty()) {
    throw_input_error(file, "targets", "at least one object", recipe_.targets.models_dir.string());
  }
  labels_ = std::make_unique<LabelRenderer>(*targets_);
  build_hulls(*targets_, target_pool_, recipe_.targets.models_dir, target_hulls_,
              target_collisions_);
  if (recipe_.has_distractor_models) {
    const ModelSelection& d = recipe_.distractor_models;
    distractors_ =
        std::make_unique<ObjectDb>(load_models(d.models_dir, anchors, file, "distractors.models"));
    distractor_pool_ = model_pool(*distractors_, d, file, "distractors.obj_ids");
    // The same model as a target and an unlabelled distractor would teach contradictions.
    std::error_code ignored;
    if (fs::equivalent(d.models_dir, recipe_.targets.models_dir, ignored)) {
      distractor_pool_.erase(
          std::remove_if(
              distractor_pool_.begin(), distractor_pool_.end(),
              [&](int id) { return std::count(target_pool_.begin(), target_pool_.end(), id) > 0; }),
          distractor_pool_.end());
    }
    build_hulls(*distractors_, distractor_pool_, d.models_dir, distractor_hulls_,
                distractor_collisions_);
    for (int id : distractor_pool_) {
      distractor_mesh_[id] = labels_->add_extra_mesh(distractors_->at(id).mesh);
    }
  }
  quad_mesh_ = labels_->add_extra_mesh(unit_quad());
  for (int k = 0; k < kShapeKindCount; ++k) {
    const TriangleMesh mesh = unit_shape_mesh(static_cast<ShapeKind>(k));
    shape_hulls_.push_back(convex_hull(mesh_points(mesh), "unit " + shape_name(ShapeKind(k))));
    shape_collisions_.push_back(collision_hull(shape_hulls_.back(), 256, 1e-3));
    shape_mesh_.push_back(labels_->add_extra_mesh(mesh));
  }
  box_mesh_ = shape_mesh_[static_cast<int>(ShapeKind::kBox)];
  pbr_ = std::make_unique<PbrRenderer>(*labels_);
  if (!recipe_.materials.surface_images.empty()) {
    surface_images_ = load_texture_folder(recipe_.materials.surface_images);
  }
}

RecipeRenderer::~RecipeRenderer() = default;

struct RecipeRenderer::Contents {
  struct Shape {
    ShapeKind kind;
    Eigen::Vector3d scale;
  };
  std::vector<int> targets, distractors;  // obj_ids
  std::vector<Shape> shapes;
};

struct RecipeRenderer::Bodies {
  std::vector<ConvexHull> shape_hulls;  // the scaled shapes' own (the models' are the renderer's)
  std::vector<CollisionHull> shape_collisions;
  std::vector<const ConvexHull*> hulls;  // targets, distractor models, shapes
  std::vector<const CollisionHull*> collisions;
};

RecipeRenderer::Contents RecipeRenderer::draw_contents(int scene_id) const {
  const Recipe& r = recipe_;
  Rng content = seeds::scene(r.seed, seeds::SceneStream::kContent, scene_id);
  Contents contents;
  contents.targets = draw_ids(target_pool_, r.targets.per_scene, content);
  if (!distractor_pool_.empty()) {
    contents.distractors = draw_ids(distractor_pool_, r.distractor_models.per_scene, content);
  }
  const int shape_count =
      content.uniform_int(r.procedural.per_scene.min, r.procedural.per_scene.max);
  for (int i = 0; i < shape_count; ++i) {
    const ShapeKind kind =
        r.procedural
            .shapes[content.uniform_int(0, static_cast<int>(r.procedural.shapes.size()) - 1)];
    const double size = content.uniform(r.procedural.size_mm.min, r.procedural.size_mm.max);
    contents.shapes.push_back({kind, sample_shape_scale(kind, size, content)});
  }
  return contents;
}

RecipeRenderer::Bodies RecipeRenderer::hulls_of(const Contents& contents) const {
  Bodies bodies;
  for (const Contents::Shape& shape : contents.shapes) {
    const int kind = static_cast<int>(shape.kind);
    bodies.shape_hulls.push_back(scaled_hull(shape_hulls_[kind], shape.scale));
    bodies.shape_collisions.push_back(scaled_collision_hull(shape_collisions_[kind], shape.scale));
  }
  for (int id : contents.targets) {
    bodies.hulls.push_back(&target_hulls_.at(id));
    bodies.collisions.push_back(&target_collisions_.at(id));
  }
  for (int id : contents.distractors) {
    bodies.hulls.push_back(&distractor_hulls_.at(id));
    bodies.collisions.push_back(&distractor_collisions_.at(id));
  }
  for (size_t i = 0; i < contents.shapes.size(); ++i) {
    bodies.hulls.push_back(&bodies.shape_hulls[i]);
    bodies.collisions.push_back(&bodies.shape_collisions[i]);
  }
  return bodies;
}

// Materials: a fixed number of draws per body and surface, whether it was kept or not. Then the
// kept bodies: targets to the ground truth, the others to the extras.
void RecipeRenderer::add_bodies(const Contents& contents, const Bodies& bodies,
                                RecipeScene& scene) const {
  const Recipe& r = recipe_;
  const ScenePlacement& placed = scene.placement;
  Rng material_rng = seeds::scene(r.seed, seeds::SceneStream::kMaterials, scene.scene_id);
  const MaterialRanges& ranges = r.materials.ranges;
  for (const StaticSurface& surface : placed.surfaces) {
    SceneExtra extra;
    extra.mesh = surface.box ? box_mesh_ : quad_mesh_;
    extra.world_from_obj = surface.world_from_unit;
    extra.scale = surface.scale;
    extra.material = sample_surface_material(material_rng, ranges, surface_images_);
    scene.extras.push_back(extra);
  }
  const size_t targets = contents.targets.size(), models = targets + contents.distractors.size();
  std::vector<Material> body_materials;
  for (size_t i = 0; i < models; ++i) {
    body_materials.push_back(sample_object_material(material_rng, ranges));
  }
  for (size_t i = 0; i < contents.shapes.size(); ++i) {
    body_materials.push_back(sample_surface_material(material_rng, ranges, surface_images_));
  }
  for (size_t i = 0; i < bodies.hulls.size(); ++i) {
    if (!placed.kept[i]) continue;
    if (i < targets) {
      scene.obj_ids.push_back(contents.targets[i]);
      scene.world_from_obj.push_back(placed.world_from_obj[i]);
      scene.materials.push_back(body_materials[i]);
      continue;
    }
    SceneExtra extra;
    extra.world_from_obj = placed.world_from_obj[i];
    extra.material = body_materials[i];
    if (i < models) {
      extra.mesh = distractor_mesh_.at(contents.distractors[i - targets]);
    } else {
      const Contents::Shape& shape = contents.shapes[i - models];
      extra.mesh = shape_mesh_[static_cast<int>(shape.kind)];
      extra.scale = shape.scale;
    }
    scene.extras.push_back(extra);
  }
}

// Cameras: around the shell centre, looking near the kept targets, clear of every surface.
std::vector<Pose> RecipeRenderer::sample_views(const Bodies& bodies, size_t targets,
                                               const RecipeScene& scene) const {
  const Recipe& r = recipe_;
  const ScenePlacement& placed = scene.placement;
  CameraScene cameras;
  cameras.shell_centre = placed.shell_centre;
  for (size_t i = 0; i < bodies.hulls.size(); ++i) {
    if (!placed.kept[i]) continue;
    const ConvexHull& hull = *bodies.hulls[i];
    const Eigen::Vector3d centre = placed.world_from_obj[i].apply(hull.centroid_mm);
    if (i < targets) cameras.look_targets.push_back(centre);
    double radius = 0;
    for (const Eigen::Vector3d& v : hull.vertices_mm) {
      radius = std::max(radius, (v - hull.centroid_mm).norm());
    }
    cameras.sphere_centres.push_back(centre);
    cameras.sphere_radii.push_back(radius);
  }
  cameras.has_floor = placed.has_floor;
  cameras.room_half_size_mm = placed.room_half_size_mm;
  const Intrinsics& K = r.camera.intrinsics;
  cameras.nearest_in_view_mm = [&](const Pose& cam_from_world) {
    RecipeScene probe;
    probe.obj_ids = scene.obj_ids;
    probe.world_from_obj = scene.world_from_obj;
    probe.extras = scene.extras;
    probe.cam_from_world = {cam_from_world};
    return nearest_in_view(*labels_, K, probe.ground_truth(0), probe.extra_instances(0));
  };
  Rng camera_rng = seeds::scene(r.seed, seeds::SceneStream::kCameras, scene.scene_id);
  return sample_cameras(r.camera, r.views, cameras, camera_rng);
}

RecipeScene RecipeRenderer::sample_scene(int scene_id) const {
  const Recipe& r = recipe_;
  RecipeScene scene;
  scene.scene_id = scene_id;
  const Contents contents = draw_contents(scene_id);
  const Bodies bodies = hulls_of(contents);
  Rng placement_rng = seeds::scene(r.seed, seeds::SceneStream::kPlacement, scene_id);
  scene.placement = place_bodies(bodies.hulls, r.placement, placement_rng, bodies.collisions);
  add_bodies(contents, bodies, scene);
  Rng light_rng = seeds::scene(r.seed, seeds::SceneStream::kLights, scene_id);
  scene.lights = sample_lights(r.lights, scene.placement.shell_centre, light_rng);
  scene.cam_from_world = sample_views(bodies, contents.targets.size(), scene);
  return scene;
}

RenderedFrame RecipeRenderer::render_labels(const RecipeScene& scene, int view) const {
  return labels_->render(recipe_.camera.intrinsics, scene.ground_truth(view), LabelPassOptions{},
                         scene.extra_instances(view));
}

FrameRecord RecipeRenderer::render_view(const RecipeScene& scene, int view) const {
  const Recipe& r = recipe_;
  const Intrinsics& K = r.camera.intrinsics;
  FrameRecord frame;
  frame.im_id = view;
  frame.camera.intrinsics = K;
  frame.camera.depth_scale = r.depth_scale;
  frame.camera.has_cam_from_world = true;
  frame.camera.cam_from_world = scene.cam_from_world[view];
  frame.gt = scene.ground_truth(view);
  const std::vector<ExtraInstance> extras = scene.extra_instances(view);
  frame.rendered = labels_->render(K, frame.gt, LabelPassOptions{}, extras);
  set_bop_visibility(*labels_, extras, r.render.bop_pixels, frame);

  const uint64_t seed = seeds::view(r.seed, scene.scene_id, view);
  cv::Mat rgb;
  if (r.render.pbr) {
    rgb = render_pbr(scene, view, r.render.pbr_options, &frame.rendered.hits);
  } else {
    rgb = shade_simple(*labels_, K, frame.gt, frame.rendered.hits, seed, extras);
  }

  // Sensor: depth noise from the clean depth and colour (before colour effects), then colour.
  const SensorSpec& s = r.sensor;
  if (s.depth_noise) {
    frame.depth_mm = apply_depth_noise(frame.rendered.labels.depth_mm, rgb, K, s.depth,
                                       seeds::of_view(seed, seeds::ViewStream::kDepthNoise));
  }
  Rng effects_rng = seeds::view_effects(seed);
  ColorEffects effects;
  effects.noise_sigma = effects_rng.uniform(s.color_noise_sigma.min, s.color_noise_sigma.max);
  effects.shot_noise = effects_rng.uniform(s.shot_noise.min, s.shot_noise.max);
  effects.blur_sigma_px = effects_rng.uniform(s.blur_sigma_px.min, s.blur_sigma_px.max);
  effects.jpeg_quality = effects_rng.uniform_int(s.jpeg_quality.min, s.jpeg_quality.max);
  if (effects.noise_sigma > 0 || effects.shot_noise > 0 || effects.blur_sigma_px > 0 ||
      effects.jpeg_quality > 0) {
    rgb = apply_color_effects(rgb, effects, seeds::of_view(seed, seeds::ViewStream::kColorEffects));
  }
  frame.rgb = rgb;
  return frame;
}

cv::Mat RecipeRenderer::render_pbr(const RecipeScene& scene, int view, const PbrOptions& options,
                                   const std::vector<RayHit>* primary_hits,
                                   uint64_t seed_salt) const {
  std::vector<Material> materials = scene.materials;
  for (const SceneExtra& extra : scene.extras) materials.push_back(extra.material);
  return pbr_->render(recipe_.camera.intrinsics, scene.ground_truth(view),
                      scene.extra_instances(view), materials,
                      lighting_in_camera(scene.lights, scene.cam_from_world[view]), options,
                      seeds::view(recipe_.seed, scene.scene_id, view) ^ seed_salt, primary_hits);
}

void RecipeRenderer::render_scene(const fs::path& split_dir, int scene_id,
                                  Progress* progress) const {
  SceneWriterOptions writer_options;
  writer_options.write_labels = recipe_.render.write_labels;
  writer_options.label_format = recipe_.render.label_format;
  writer_options.label_compression = recipe_.render.label_compression;
  SceneWriter writer(split_dir, scene_id, writer_options);
  const RecipeScene scene = sample_scene(scene_id);
  for (int view = 0; view < static_cast<int>(scene.cam_from_world.size()); ++view) {
    writer.add_frame(render_view(scene, view));
    if (progress) progress->advance();
  }
  writer.finish();
}

DatasetRunSummary render_recipe_dataset(const Recipe& recipe, const RecipeRunOptions& options,
                                        Progress* progress) {
  const std::vector<int> scene_ids = select_scenes(recipe, options);
  const RecipeRenderer renderer(recipe);
  ensure_writable_directory(options.dataset_dir);
  ImageCamera dataset_camera;
  dataset_camera.intrinsics = recipe.camera.intrinsics;
  dataset_camera.depth_scale = recipe.depth_scale;
  write_camera_json(options.dataset_dir / "camera.json", dataset_camera);
  // The targets' models (with the anchors the labels use), once: shards write the same bytes.
  const fs::path models_dir = options.dataset_dir / "models";
  std::error_code ignored;
  if (!fs::exists(models_dir / "models_info.json") &&
      !fs::equivalent(models_dir, recipe.targets.models_dir, ignored)) {
    renderer.targets().save(models_dir);
  }
  const fs::path split_dir = options.dataset_dir / recipe.split;
  ensure_writable_directory(split_dir);

  DatasetRunSummary summary;
  std::vector<int> pending;
  for (int scene_id : scene_ids) {
    if (scene_is_complete(split_dir, scene_id)) {
      ++summary.scenes_skipped;
      if (progress) progress->advance(recipe.views);
    } else {
      pending.push_back(scene_id);
    }
  }
  // A scene is rendered under its lock: another run on the same folder (an overlapping shard, a
  // second command by mistake) skips the scenes this one holds, and the other way round.
  std::atomic<int> rendered{0}, busy{0}, done_meanwhile{0};
  // Without TBB's cancellation (parallel_jobs.h): a failed scene must not cut short the scenes
  // being rendered beside it.
  run_parallel_jobs(pending.size(), [&](size_t i) {
    const int scene_id = pending[i];
    const std::optional<FileLock> lock = FileLock::try_lock(scene_lock_file(split_dir, scene_id));
    if (!lock) {
      ++busy;
    } else if (scene_is_complete(split_dir, scene_id)) {
      ++done_meanwhile;  // the run that held the lock finished it
    } else {
      renderer.render_scene(split_dir, scene_id, progress);
      ++rendered;
      return;
    }
    if (progress) progress->advance(recipe.views);
  });
  summary.scenes_rendered = rendered;
  summary.scenes_skipped += done_meanwhile;
  summary.scenes_busy = busy;
  summary.images = summary.scenes_rendered * recipe.views;
  return summary;
}

}  // namespace rdpn
