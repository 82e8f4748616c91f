#include "tests/render/test_scenes.h"

#include <algorithm>
#include <cmath>

#include "render/geometry/look_at.h"
#include "render/util/error.h"
#include "render/util/random.h"

namespace rdpn::test {

std::vector<GtInstance> SampledScene::ground_truth(int view) const {
  std::vector<GtInstance> gt;
  for (size_t i = 0; i < obj_ids.size(); ++i) {
    gt.push_back({obj_ids[i], cam_from_world[view] * world_from_obj[i]});
  }
  return gt;
}

double bounding_radius_mm(const ModelInfo& info) {
  return 0.5 * info.size_mm.norm();
}

namespace {

std::vector<int> draw_objects(const ObjectDb& db, const FlyingSceneOptions& options, Rng& rng) {
  std::vector<int> pool = options.obj_ids.empty() ? db.ids() : options.obj_ids;
  if (pool.empty()) throw_input_error("scene options", "objects", "at least one object", "none");
  for (int id : pool) db.at(id);  // unknown ids throw here, naming the id
  if (options.objects_min < 1 || options.objects_max < options.objects_min) {
    throw_input_error(
        "scene options", "objects per scene", "1 <= min <= max",
        std::to_string(options.objects_min) + ":" + std::to_string(options.objects_max));
  }
  const int max_count = std::min<int>(options.objects_max, static_cast<int>(pool.size()));
  const int count = rng.uniform_int(std::min(options.objects_min, max_count), max_count);
  // Partial Fisher-Yates shuffle: the first `count` entries are the draw.
  for (int i = 0; i < count; ++i) std::swap(pool[i], pool[rng.uniform_int(i, pool.size() - 1)]);
  pool.resize(count);
  return pool;
}

}  // namespace

SampledScene sample_flying_scene(const ObjectDb& db, const FlyingSceneOptions& options,
                                 uint64_t seed, int scene_id) {
  if (options.views < 1)
    throw_input_error("scene options", "views", ">= 1", std::to_string(options.views));
  Rng rng = Rng(seed, static_cast<uint64_t>(scene_id));
  SampledScene scene;
  scene.obj_ids = draw_objects(db, options, rng);

  // Objects are placed one by one at random points of a ball whose radius grows when a
  // placement fails; bounding spheres that do not overlap guarantee non-intersecting meshes.
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> radii;
  double cluster_radius = 0;
  for (int id : scene.obj_ids) cluster_radius += 0.5 * bounding_radius_mm(db.at(id).info);
  for (int id : scene.obj_ids) {
    const ModelInfo& info = db.at(id).info;
    const double radius = bounding_radius_mm(info);
    Eigen::Vector3d centre;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 0 && attempt % 50 == 0) cluster_radius *= 1.2;
      centre = rng.unit_vector() * cluster_radius * std::cbrt(rng.uniform());
      bool free = true;
      for (size_t j = 0; j < centres.size() && free; ++j) {
        free = (centre - centres[j]).norm() > radius + radii[j];
      }
      if (free) break;
    }
    centres.push_back(centre);
    radii.push_back(radius);
    Pose world_from_obj;
    world_from_obj.R = rng.rotation();
    // Place the bbox centre (not the model origin) at the sampled point.
    world_from_obj.t_mm = centre - world_from_obj.R * info.bbox_centre_mm();
    scene.world_from_obj.push_back(world_from_obj);
  }

  // Cameras stay outside every object's bounding sphere (with 50 mm to spare).
  double clearance = 0;
  for (size_t i = 0; i < centres.size(); ++i) {
    clearance = std::max(clearance, centres[i].norm() + radii[i] + 50.0);
  }
  for (int view = 0; view < options.views; ++view) {
    const double distance =
        std::max(clearance, rng.uniform(options.distance_min_mm, options.distance_max_mm));
    const Eigen::Vector3d position = rng.unit_vector() * distance;
    const Eigen::Vector3d target = rng.unit_vector() * options.look_jitter_mm * rng.uniform();
    scene.cam_from_world.push_back(look_at(position, target, rng.uniform(-M_PI, M_PI)));
  }
  return scene;
}

GtInstance instance_at(int obj_id, double x, double y, double z) {
  GtInstance g;
  g.obj_id = obj_id;
  g.cam_from_obj.R = Eigen::Matrix3d::Identity();
  g.cam_from_obj.t_mm = Eigen::Vector3d(x, y, z);
  return g;
}

}  // namespace rdpn::test
