#include "render/geometry/look_at.h"

#include <Eigen/Geometry>
#include <cmath>

namespace rdpn {

Pose look_at(const Eigen::Vector3d& position_world, const Eigen::Vector3d& target_world,
             double roll_rad) {
  const Eigen::Vector3d forward = (target_world - position_world).normalized();
  // Any "down" hint not parallel to the forward axis, then rolled about it.
  Eigen::Vector3d hint =
      std::abs(forward.z()) < 0.9 ? Eigen::Vector3d(0, 0, -1) : Eigen::Vector3d(0, 1, 0);
  Eigen::Vector3d down = (hint - hint.dot(forward) * forward).normalized();
  down = Eigen::AngleAxisd(roll_rad, forward) * down;
  const Eigen::Vector3d right = down.cross(forward);
  Pose cam_from_world;
  cam_from_world.R.row(0) = right.transpose();
  cam_from_world.R.row(1) = down.transpose();
  cam_from_world.R.row(2) = forward.transpose();
  cam_from_world.t_mm = -(cam_from_world.R * position_world);
  return cam_from_world;
}

}  // namespace rdpn
