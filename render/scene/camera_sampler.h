#pragma once
// Cameras on a shell around a scene (world frame: z up, mm), as BlenderProc's BOP recipes place
// them: a position at a random radius, elevation and azimuth around the shell centre, looking at
// a point near a random target (its centre plus a random offset in a ball), rolled at random
// about the viewing axis. A position is accepted when it keeps min_distance_mm from every body
// (bounding spheres), from the floor and walls, and from the nearest surface in view (a coarse
// depth image traced by the caller). After max_attempts the best attempt is taken.
#include <Eigen/Core>
#include <functional>
#include <vector>

#include "render/geometry/pose.h"
#include "render/scene/recipe.h"
#include "render/util/random.h"

namespace rdpn {

struct CameraScene {
  Eigen::Vector3d shell_centre = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> look_targets;    // world points to look near (target centres)
  std::vector<Eigen::Vector3d> sphere_centres;  // bounding spheres of every body
  std::vector<double> sphere_radii;
  bool has_floor = false;
  double floor_z_mm = 0;
  double room_half_size_mm = 0;  // walls at +-this (0: none)
  // Camera z of the nearest surface seen from cam_from_world (e.g. a coarse depth image's
  // minimum); empty: no in-view check.
  std::function<double(const Pose& cam_from_world)> nearest_in_view_mm;
};

/// `views` cameras (cam_from_world, OpenCV frame) for `scene`. Uses a fixed pattern of draws
/// from `rng` per attempt: same inputs and generator state, same cameras.
std::vector<Pose> sample_cameras(const CameraSpec& spec, int views, const CameraScene& scene,
                                 Rng& rng);

/// The clearance of a camera position to the scene's bodies, floor and walls (mm; negative
/// inside something). The in-view check is separate.
double camera_clearance_mm(const Eigen::Vector3d& position_world, const CameraScene& scene);

}  // namespace rdpn
