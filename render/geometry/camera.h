#pragma once
// Pinhole camera. Pixel convention (DESIGN.md): integer pixel (u, v) has its centre at image
// coordinates (u, v), so the ray of pixel (u, v) goes through K^-1 (u, v, 1). OpenCV frame: x
// right, y down, z forward. All lengths in millimetres.
#include <Eigen/Core>
#include <string>

namespace rdpn {

struct Intrinsics {
  double fx = 0, fy = 0;  // focal lengths, pixels
  double cx = 0, cy = 0;  // principal point, pixels (pixel-centre convention above)
  int width = 0, height = 0;

  /// LM / LM-O Primesense intrinsics at 640 x 480 (BOP's lmo camera.json).
  static Intrinsics lmo();
  /// From a row-major 3x3 K (BOP's cam_K); throws rdpn::Error naming `where` for skew != 0 or a
  /// last row other than (0, 0, 1).
  static Intrinsics from_cam_K(const double cam_K[9], int width, int height,
                               const std::string& where);

  Eigen::Matrix3d K() const;

  /// Direction of the ray through image point (u, v), scaled so its z is 1: the hit distance
  /// along it equals camera z (depth).
  Eigen::Vector3d ray_direction_z1(double u, double v) const {
    return {(u - cx) / fx, (v - cy) / fy, 1.0};
  }
  /// Image coordinates of a camera-frame point (z > 0).
  Eigen::Vector2d project(const Eigen::Vector3d& xyz_cam) const {
    return {fx * xyz_cam.x() / xyz_cam.z() + cx, fy * xyz_cam.y() / xyz_cam.z() + cy};
  }
  /// Camera-frame point of pixel (u, v) at depth z (mm).
  Eigen::Vector3d back_project(double u, double v, double depth_mm) const {
    return ray_direction_z1(u, v) * depth_mm;
  }
};

}  // namespace rdpn
