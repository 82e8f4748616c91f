#include "render/appearance/shading.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "render/util/random.h"

namespace rdpn {
namespace {

// Smooth value noise in [0, 1] on a lattice of `cell` pixels, hashed from the seed.
double value_noise(uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  auto lattice = [seed](int64_t i, int64_t j) {
    return static_cast<double>(mix64(seed ^ mix64(static_cast<uint64_t>(i) * 73856093ull ^
                                                  static_cast<uint64_t>(j) * 19349663ull)) >>
                               11) *
           0x1.0p-53;
  };
  const int64_t i = static_cast<int64_t>(fx), j = static_cast<int64_t>(fy);
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  const double top = lattice(i, j) * (1 - sx) + lattice(i + 1, j) * sx;
  const double bottom = lattice(i, j + 1) * (1 - sx) + lattice(i + 1, j + 1) * sx;
  return top * (1 - sy) + bottom * sy;
}

Eigen::Vector3f background(uint64_t seed, int u, int v, const Eigen::Vector3f& tint) {
  const double n =
      0.6 * value_noise(seed, u / 64.0, v / 64.0) + 0.4 * value_noise(seed + 1, u / 12.0, v / 12.0);
  return tint * static_cast<float>(0.15 + 0.35 * n);
}

uint8_t encode(float linear) {
  const float gamma = std::pow(std::clamp(linear, 0.f, 1.f), 1.f / 2.2f);
  return static_cast<uint8_t>(std::lround(gamma * 255.f));
}

}  // namespace

cv::Mat shade_simple(const LabelRenderer& renderer, const Intrinsics& camera,
                     const std::vector<GtInstance>& instances, const std::vector<RayHit>& hits,
                     uint64_t background_seed, const std::vector<ExtraInstance>& extras) {
  cv::Mat image(camera.height, camera.width, CV_8UC3);
  // Per scene index: its mesh and the matrix that takes object normals to the camera frame.
  std::vector<const TriangleMesh*> meshes;
  std::vector<Eigen::Matrix3f> normal_to_cam;
  const std::vector<MeshInstance> placed = renderer.mesh_instances(instances, extras);
  for (size_t i = 0; i < placed.size(); ++i) {
    meshes.push_back(&renderer.mesh_at(static_cast<int>(i), instances, extras));
    normal_to_cam.push_back(
        (placed[i].cam_from_obj.R * placed[i].scale.cwiseInverse().asDiagonal()).cast<float>());
  }
  Rng tint_rng(background_seed, 0);
  const Eigen::Vector3f tint(static_cast<float>(tint_rng.uniform(0.6, 1.0)),
                             static_cast<float>(tint_rng.uniform(0.6, 1.0)),
                             static_cast<float>(tint_rng.uniform(0.6, 1.0)));
  const Eigen::Vector3f key_light = Eigen::Vector3f(-0.4f, -0.7f, -0.6f).normalized();

  tbb::parallel_for(tbb::blocked_range<int>(0, camera.height, 16), [&](const auto& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      auto* row = image.ptr<cv::Vec3b>(v);
      for (int u = 0; u < camera.width; ++u) {
        const RayHit& hit = hits[static_cast<size_t>(v) * camera.width + u];
        Eigen::Vector3f rgb;
        if (!hit.hit()) {
          rgb = background(background_seed, u, v, tint);
        } else {
          const TriangleMesh& mesh = *meshes[hit.instance];
          const auto& face = mesh.faces[hit.triangle];
          const float w = 1.f - hit.bary_u - hit.bary_v;
          Eigen::Vector3f albedo(0.7f, 0.7f, 0.7f);
          if (mesh.has_colors()) {
            albedo = w * mesh.colors[face[0]] + hit.bary_u * mesh.colors[face[1]] +
                     hit.bary_v * mesh.colors[face[2]];
            // File colours are 8-bit display values: back to linear before lighting.
            albedo = albedo.array().pow(2.2f).matrix();
          }
          Eigen::Vector3f normal_obj;
          if (mesh.has_normals()) {
            normal_obj = w * mesh.normals[face[0]] + hit.bary_u * mesh.normals[face[1]] +
                         hit.bary_v * mesh.normals[face[2]];
          } else {
            normal_obj = (mesh.vertices_mm[face[1]] - mesh.vertices_mm[face[0]])
                             .cross(mesh.vertices_mm[face[2]] - mesh.vertices_mm[face[0]]);
          }
          const Eigen::Vector3f normal = (normal_to_cam[hit.instance] * normal_obj).normalized();
          const Eigen::Vector3f view = -camera.ray_direction_z1(u, v).cast<float>().normalized();
          // Light both faces of thin parts: flip normals that face away from the viewer.
          const Eigen::Vector3f n = normal.dot(view) < 0 ? -normal : normal;
          const float diffuse =
              0.55f * std::max(0.f, n.dot(view)) + 0.45f * std::max(0.f, n.dot(-key_light));
          rgb = albedo * (0.15f + 0.85f * diffuse);
        }
        // OpenCV images are BGR.
        row[u] = cv::Vec3b(encode(rgb.z()), encode(rgb.y()), encode(rgb.x()));
      }
    }
  });
  return image;
}

}  // namespace rdpn
