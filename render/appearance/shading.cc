#include "render/appearance/shading.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "render/appearance/display_byte.h"
#include "render/util/random.h"

namespace rdpn {
namespace {

// Smooth value noise in [0, 1] on a lattice of `cell` pixels, hashed from the seed, along one
// image row: the lattice values the row reads are hashed once per row, not per pixel.
class RowValueNoise {
 public:
  /// The noise at (u / cell, v / cell) for u in [0, width).
  RowValueNoise(uint64_t seed, double cell, int v, int width) : seed_(seed), cell_(cell) {
    const double y = v / cell;
    const double fy = std::floor(y);
    j_ = static_cast<int64_t>(fy);
    const double ty = y - fy;
    sy_ = ty * ty * (3 - 2 * ty);
    const int64_t last = static_cast<int64_t>(std::floor((width - 1) / cell)) + 1;
    for (int64_t i = 0; i <= last; ++i) {
      top_.push_back(lattice(i, j_));
      bottom_.push_back(lattice(i, j_ + 1));
    }
  }

  double at(int u) const {
    const double x = u / cell_;
    const double fx = std::floor(x);
    const size_t i = static_cast<size_t>(fx);
    const double tx = x - fx;
    const double sx = tx * tx * (3 - 2 * tx);
    const double top = top_[i] * (1 - sx) + top_[i + 1] * sx;
    const double bottom = bottom_[i] * (1 - sx) + bottom_[i + 1] * sx;
    return top * (1 - sy_) + bottom * sy_;
  }

 private:
  double lattice(int64_t i, int64_t j) const {
    return static_cast<double>(mix64(seed_ ^ mix64(static_cast<uint64_t>(i) * 73856093ull ^
                                                   static_cast<uint64_t>(j) * 19349663ull)) >>
                               11) *
           0x1.0p-53;
  }

  uint64_t seed_;
  double cell_;
  int64_t j_ = 0;
  double sy_ = 0;
  std::vector<double> top_, bottom_;  // lattice(i, j), lattice(i, j + 1) for i = 0, 1, ...
};

/// The background of row v: two octaves of value noise (cells of 64 and 12 pixels) times `tint`.
class BackgroundRow {
 public:
  BackgroundRow(uint64_t seed, int v, int width, const Eigen::Vector3f& tint)
      : coarse_(seed, 64.0, v, width), fine_(seed + 1, 12.0, v, width), tint_(tint) {}

  Eigen::Vector3f at(int u) const {
    const double n = 0.6 * coarse_.at(u) + 0.4 * fine_.at(u);
    return tint_ * static_cast<float>(0.15 + 0.35 * n);
  }

 private:
  RowValueNoise coarse_, fine_;
  Eigen::Vector3f tint_;
};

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
      const BackgroundRow background(background_seed, v, camera.width, tint);
      for (int u = 0; u < camera.width; ++u) {
        const RayHit& hit = hits[static_cast<size_t>(v) * camera.width + u];
        Eigen::Vector3f rgb;
        if (!hit.hit()) {
          rgb = background.at(u);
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
        row[u] = cv::Vec3b(gamma22_byte(rgb.z()), gamma22_byte(rgb.y()), gamma22_byte(rgb.x()));
      }
    }
  });
  return image;
}

}  // namespace rdpn
