#pragma once
// Cameras pointed at a point: the pose of a camera from where it is and what it looks at.
#include <Eigen/Core>

#include "render/geometry/pose.h"

namespace rdpn {

/// Camera at `position_world` looking at `target_world`, rolled by `roll_rad` about its axis
/// (OpenCV frame: x right, y down, z forward). Returns cam_from_world (mm).
Pose look_at(const Eigen::Vector3d& position_world, const Eigen::Vector3d& target_world,
             double roll_rad);

}  // namespace rdpn
