#include "render/scene/camera_sampler.h"

#include <algorithm>
#include <cmath>

#include "render/geometry/look_at.h"
#include "render/util/error.h"

namespace rdpn {

double camera_clearance_mm(const Eigen::Vector3d& position_world, const CameraScene& scene) {
  double clearance = 1e300;
  for (size_t i = 0; i < scene.sphere_centres.size(); ++i) {
    clearance = std::min(clearance,
                         (position_world - scene.sphere_centres[i]).norm() - scene.sphere_radii[i]);
  }
  if (scene.has_floor) clearance = std::min(clearance, position_world.z() - scene.floor_z_mm);
  if (scene.room_half_size_mm > 0) {
    clearance = std::min(clearance, scene.room_half_size_mm - std::abs(position_world.x()));
    clearance = std::min(clearance, scene.room_half_size_mm - std::abs(position_world.y()));
  }
  return clearance;
}

std::vector<Pose> sample_cameras(const CameraSpec& spec, int views, const CameraScene& scene,
                                 Rng& rng) {
  constexpr double kDeg = M_PI / 180;
  std::vector<Pose> cameras;
  for (int view = 0; view < views; ++view) {
    Pose best;
    double best_clearance = -1e300;
    for (int attempt = 0; attempt < spec.max_attempts; ++attempt) {
      const double radius = rng.uniform(spec.radius_mm.min, spec.radius_mm.max);
      // Uniform on the shell's zone between the two elevations (uniform in sin(elevation)).
      const double s_lo = std::sin(spec.elevation_deg.min * kDeg);
      const double s_hi = std::sin(spec.elevation_deg.max * kDeg);
      const double elevation = std::asin(std::clamp(rng.uniform(s_lo, s_hi), -1.0, 1.0));
      const double azimuth = rng.uniform(0, 2 * M_PI);
      const Eigen::Vector3d position =
          scene.shell_centre + radius * Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                                        std::cos(elevation) * std::sin(azimuth),
                                                        std::sin(elevation));
      Eigen::Vector3d target = scene.shell_centre;
      const int pick = rng.uniform_int(0, std::max<int>(0, scene.look_targets.size() - 1));
      if (!scene.look_targets.empty()) target = scene.look_targets[pick];
      target += rng.unit_vector() * spec.look_at_jitter_mm * std::cbrt(rng.uniform());
      const double roll = rng.uniform(spec.roll_deg.min, spec.roll_deg.max) * kDeg;
      if ((target - position).norm() < 1e-6) continue;
      const Pose cam_from_world = look_at(position, target, roll);
      double clearance = camera_clearance_mm(position, scene);
      if (clearance >= spec.min_distance_mm && scene.nearest_in_view_mm) {
        clearance = std::min(clearance, scene.nearest_in_view_mm(cam_from_world));
      }
      if (clearance > best_clearance) {
        best_clearance = clearance;
        best = cam_from_world;
      }
      if (clearance >= spec.min_distance_mm) break;
    }
    cameras.push_back(best);
  }
  return cameras;
}

}  // namespace rdpn
