#include "render/geometry/camera.h"

#include <cmath>
#include <string>

#include "render/util/error.h"

namespace rdpn {

Intrinsics Intrinsics::lmo() {
  Intrinsics k;
  k.fx = 572.4114;
  k.fy = 573.57043;
  k.cx = 325.2611;
  k.cy = 242.04899;
  k.width = 640;
  k.height = 480;
  return k;
}

Intrinsics Intrinsics::from_cam_K(const double cam_K[9], int width, int height,
                                  const std::string& where) {
  if (cam_K[1] != 0.0) throw_input_error(where, "cam_K[1] (skew)", "0", std::to_string(cam_K[1]));
  if (cam_K[3] != 0.0 || cam_K[6] != 0.0 || cam_K[7] != 0.0 || cam_K[8] != 1.0) {
    throw_input_error(where, "cam_K",
                      "a pinhole matrix with rows 2 and 3 of the form "
                      "(0, fy, cy), (0, 0, 1)",
                      "other values");
  }
  if (!(cam_K[0] > 0) || !(cam_K[4] > 0) || !std::isfinite(cam_K[2]) || !std::isfinite(cam_K[5])) {
    throw_input_error(where, "cam_K", "positive finite fx and fy",
                      std::to_string(cam_K[0]) + ", " + std::to_string(cam_K[4]));
  }
  Intrinsics k;
  k.fx = cam_K[0];
  k.cx = cam_K[2];
  k.fy = cam_K[4];
  k.cy = cam_K[5];
  k.width = width;
  k.height = height;
  return k;
}

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

}  // namespace rdpn
