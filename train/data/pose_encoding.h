#pragma once
// The trainer's pose parameterisation (GDR-Net, used by RDPN):
//
// - Rotation: allocentric, as the 6D representation of Zhou et al. 2019: the first two columns
//   of the rotation matrix; decoding Gram-Schmidt-orthonormalises them and adds their cross
//   product as the third column.
// - Allocentric vs egocentric: R_ego = R_view R_allo, where R_view is the smallest rotation that
//   takes the camera's z axis (0, 0, 1) to the viewing ray t / |t| of the object's origin.
// - Translation, SITE (scale-invariant translation): with the object's origin projected to
//   (o_x, o_y) by K_org and the square crop box (centre c, side s, crop size n):
//     site = ((o_x - c_x) / s, (o_y - c_y) / s, t_z_m / (n / s)),  t_z_m = t_z / 1000 (metres).
//   Decoding inverts it: t = t_z K_org^-1 (o_x, o_y, 1).
#include <torch/torch.h>

#include <Eigen/Core>

#include "render/geometry/camera.h"
#include "train/data/crop.h"

namespace rdpn::train {

// ---- Eigen (one pose) ----
Eigen::Matrix<double, 6, 1> rotation_to_6d(const Eigen::Matrix3d& r);
Eigen::Matrix3d rotation_from_6d(const Eigen::Matrix<double, 6, 1>& d6);
/// R_view for a translation t (mm): rotates (0, 0, 1) onto t / |t|.
Eigen::Matrix3d view_rotation(const Eigen::Vector3d& t_mm);
Eigen::Matrix3d allocentric_from_egocentric(const Eigen::Matrix3d& r_ego, const Eigen::Vector3d& t);
Eigen::Matrix3d egocentric_from_allocentric(const Eigen::Matrix3d& r_allo,
                                            const Eigen::Vector3d& t);
Eigen::Vector3d site_encode(const Eigen::Vector3d& t_mm, const Intrinsics& k_org,
                            const CropBox& box, int n);
Eigen::Vector3d site_decode(const Eigen::Vector3d& site, const Intrinsics& k_org,
                            const CropBox& box, int n);

// ---- torch (batched, differentiable) ----
/// [B, 6] -> [B, 3, 3].
torch::Tensor rotation_from_6d(const torch::Tensor& d6);
/// [B, 3] translations -> [B, 3, 3] view rotations.
torch::Tensor view_rotation(const torch::Tensor& t);
/// site [B, 3], k_org [B, 3, 3], box [B, 3] (centre x, centre y, side), n -> t [B, 3] (mm).
torch::Tensor site_decode(const torch::Tensor& site, const torch::Tensor& k_org,
                          const torch::Tensor& box, int n);

}  // namespace rdpn::train
