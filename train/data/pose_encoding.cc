#include "train/data/pose_encoding.h"

#include <Eigen/Geometry>
#include <cmath>

namespace rdpn::train {

Eigen::Matrix<double, 6, 1> rotation_to_6d(const Eigen::Matrix3d& r) {
  Eigen::Matrix<double, 6, 1> d6;
  d6 << r.col(0), r.col(1);
  return d6;
}

Eigen::Matrix3d rotation_from_6d(const Eigen::Matrix<double, 6, 1>& d6) {
  const Eigen::Vector3d x = d6.head<3>().normalized();
  const Eigen::Vector3d z = x.cross(d6.tail<3>()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  return r;
}

Eigen::Matrix3d view_rotation(const Eigen::Vector3d& t_mm) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), t_mm.normalized())
      .toRotationMatrix();
}

Eigen::Matrix3d allocentric_from_egocentric(const Eigen::Matrix3d& r_ego,
                                            const Eigen::Vector3d& t) {
  return view_rotation(t).transpose() * r_ego;
}

Eigen::Matrix3d egocentric_from_allocentric(const Eigen::Matrix3d& r_allo,
                                            const Eigen::Vector3d& t) {
  return view_rotation(t) * r_allo;
}

Eigen::Vector3d site_encode(const Eigen::Vector3d& t_mm, const Intrinsics& k_org,
                            const CropBox& box, int n) {
  const Eigen::Vector2d o = k_org.project(t_mm);
  return {(o.x() - box.centre.x()) / box.side, (o.y() - box.centre.y()) / box.side,
          t_mm.z() / 1000.0 / (n / box.side)};
}

Eigen::Vector3d site_decode(const Eigen::Vector3d& site, const Intrinsics& k_org,
                            const CropBox& box, int n) {
  const double z_mm = site.z() * (n / box.side) * 1000.0;
  const double ox = box.centre.x() + site.x() * box.side;
  const double oy = box.centre.y() + site.y() * box.side;
  return k_org.back_project(ox, oy, z_mm);
}

torch::Tensor rotation_from_6d(const torch::Tensor& d6) {
  namespace F = torch::nn::functional;
  const auto x = F::normalize(d6.slice(1, 0, 3), F::NormalizeFuncOptions().dim(1).eps(1e-8));
  const auto z = F::normalize(torch::cross(x, d6.slice(1, 3, 6), 1),
                              F::NormalizeFuncOptions().dim(1).eps(1e-8));
  const auto y = torch::cross(z, x, 1);
  return torch::stack({x, y, z}, 2);  // columns
}

torch::Tensor view_rotation(const torch::Tensor& t) {
  // Rodrigues for the rotation taking e_z to d = t / |t|: axis e_z x d, cos = d_z.
  const auto d = t / t.norm(2, 1, true).clamp_min(1e-12);
  const auto dx = d.select(1, 0), dy = d.select(1, 1), dz = d.select(1, 2);
  // R = I + [v]x + [v]x^2 / (1 + c), v = (-d_y, d_x, 0), c = d_z (d_z > -1 for objects in front).
  const auto k = 1.0 / (1.0 + dz).clamp_min(1e-12);
  const auto one = torch::ones_like(dz);
  const auto r00 = one - dx * dx * k, r01 = -dx * dy * k, r02 = dx;
  const auto r10 = -dx * dy * k, r11 = one - dy * dy * k, r12 = dy;
  const auto r20 = -dx, r21 = -dy, r22 = dz;
  return torch::stack({r00, r01, r02, r10, r11, r12, r20, r21, r22}, 1).view({-1, 3, 3});
}

torch::Tensor site_decode(const torch::Tensor& site, const torch::Tensor& k_org,
                          const torch::Tensor& box, int n) {
  const auto side = box.select(1, 2);
  const auto z_mm = site.select(1, 2) * (n / side) * 1000.0;
  const auto ox = box.select(1, 0) + site.select(1, 0) * side;
  const auto oy = box.select(1, 1) + site.select(1, 1) * side;
  const auto fx = k_org.select(1, 0).select(1, 0), fy = k_org.select(1, 1).select(1, 1);
  const auto cx = k_org.select(1, 0).select(1, 2), cy = k_org.select(1, 1).select(1, 2);
  return torch::stack({(ox - cx) / fx * z_mm, (oy - cy) / fy * z_mm, z_mm}, 1);
}

}  // namespace rdpn::train
