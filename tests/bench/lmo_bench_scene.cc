// The PBR benchmarks' LM-O frame (lmo_bench_scene.h).
#include "tests/bench/lmo_bench_scene.h"

#include <Eigen/Dense>

#include "render/util/random.h"

namespace rdpn::bench {
namespace {

TriangleMesh unit_quad() {
  TriangleMesh mesh;
  for (float y : {-0.5f, 0.5f}) {
    for (float x : {-0.5f, 0.5f}) mesh.vertices_mm.emplace_back(x, y, 0.f);
  }
  mesh.faces = {{0, 1, 3}, {0, 3, 2}};
  return mesh;
}

Eigen::Vector3d centroid_of(const std::vector<GtInstance>& instances) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& instance : instances) centroid += instance.cam_from_obj.t_mm;
  return centroid / static_cast<double>(instances.size());
}

// A floor under the objects: the least-squares plane through their centres, moved 40 mm away
// from the camera, as a 3 m x 3 m quad.
ExtraInstance floor_under(const std::vector<GtInstance>& instances, int handle) {
  const Eigen::Vector3d centroid = centroid_of(instances);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& instance : instances) {
    const Eigen::Vector3d d = instance.cam_from_obj.t_mm - centroid;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);  // smallest eigenvalue
  if (normal.dot(centroid) > 0) normal = -normal;         // towards the camera
  ExtraInstance floor;
  floor.mesh = handle;
  // Object z axis = normal; x, y complete a right-handed frame.
  const Eigen::Vector3d x_axis = normal.unitOrthogonal();
  floor.cam_from_obj.R.col(0) = x_axis;
  floor.cam_from_obj.R.col(1) = normal.cross(x_axis);
  floor.cam_from_obj.R.col(2) = normal;
  floor.cam_from_obj.t_mm = centroid - 40.0 * normal;
  floor.scale = {3000, 3000, 1};
  return floor;
}

}  // namespace

LmoBenchScene::LmoBenchScene(const std::filesystem::path& lmo, bool constant_floor) {
  db = std::make_unique<ObjectDb>(ObjectDb::load(lmo / "models", 32));
  labels = std::make_unique<LabelRenderer>(*db);
  const int floor_mesh = labels->add_extra_mesh(unit_quad());
  pbr = std::make_unique<PbrRenderer>(*labels);

  const std::filesystem::path scene_dir = lmo / "conformance" / "test" / "000002";
  const SceneGt gt = read_scene_gt(scene_dir / "scene_gt.json");
  const SceneCamera cameras = read_scene_camera(scene_dir / "scene_camera.json", 640, 480);
  im_id = gt.begin()->first;
  instances = gt.begin()->second;
  camera = cameras.at(im_id).intrinsics;
  extras = {floor_under(instances, floor_mesh)};
  const Eigen::Vector3d up = extras[0].cam_from_obj.R.col(2);  // floor normal, camera side

  // Materials and lights as a recipe would draw them.
  Rng rng(2024, static_cast<uint64_t>(im_id));
  for (size_t i = 0; i < instances.size(); ++i) materials.push_back(sample_object_material(rng));
  materials.push_back(sample_surface_material(rng));
  if (constant_floor) {
    Material& floor = materials.back();
    floor.albedo = AlbedoSource::kConstant;
    floor.base_color = 0.5f * (floor.procedural.color_a + floor.procedural.color_b);
  }
  const Eigen::Vector3d centroid = centroid_of(instances);
  lighting.environment = {0.08f, 0.08f, 0.09f};
  lighting.area_lights = {
      AreaLight::facing(centroid + 900.0 * up, -up, 500, 500, Eigen::Vector3f(5.f, 5.f, 4.8f))};
  PointLight point;
  point.position_cam_mm = centroid + 600.0 * up + Eigen::Vector3d(-400, 0, -300);
  point.intensity = 0.5f;
  point.color = {1.f, 0.9f, 0.8f};
  lighting.point_lights = {point};
}

}  // namespace rdpn::bench
