#pragma once
// Rigid poses. A pose maps model to camera: X_cam = R * X_obj + t (BOP's cam_R_m2c, cam_t_m2c),
// translation in millimetres. Name variables destination_from_source (cam_from_obj).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rdpn {

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_mm = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return R * x + t_mm; }
  Pose inverse() const { return {R.transpose(), -(R.transpose() * t_mm)}; }
  /// (this * other)(x) = this(other(x)).
  Pose operator*(const Pose& other) const { return {R * other.R, R * other.t_mm + t_mm}; }
};

}  // namespace rdpn
