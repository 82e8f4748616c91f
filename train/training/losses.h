#pragma once
// RDPN's losses (DESIGN.md section 5), summed with weights (all 1 by default):
//   mask      mean |mask map - visible mask| over all pixels; the map is the sigmoid of the mask
//             logit, or the raw channel with model.mask_output raw (NetOutput::mask)
//   region    cross-entropy of the K + 1 region logits, mean over visible pixels
//   coord     L1 of the residual (or plain coordinates), summed over x, y, z, mean over visible
//             pixels; the targets are normalised as object_table.h's ResidualNorm says
//   rot       point matching: mean over points and axes of |R_pred p - R_sym p| (rot_sum_xyz:
//             summed over x, y, z per point, three times that, as GDR-Net's pm_loss), p the model
//             points divided by the largest extent, R_sym the symmetric ground truth closest to
//             the prediction (in this same distance, on at most 256 of the points spread over
//             them); allocentric rotations
//   centroid  mean L1 of the SITE centroid offsets; z: mean L1 of the SITE relative depth
#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

#include "train/data/object_table.h"
#include "train/model/net.h"

namespace rdpn::train {

struct LossWeights {
  double mask = 1, region = 1, coord = 1, rot = 1, centroid = 1, z = 1;
  bool rot_sum_xyz = false;  // point-matching per point summed over x, y, z (false: mean, 1/3)
};

struct LossTargets {
  torch::Tensor mask;      // [B, 1, m, m] 0 / 1
  torch::Tensor region;    // [B, m, m] int64 (residual mode)
  torch::Tensor coord;     // [B, 3, m, m] residual (RDPN) or plain coordinates
  torch::Tensor rot_allo;  // [B, 3, 3]
  torch::Tensor site;      // [B, 3]
  torch::Tensor obj_row;   // [B] int64 rows of the ObjectTable
};

struct LossTerms {
  torch::Tensor mask, region, coord, rot, centroid, z, total;
  /// (name, value) of every defined term, total last: the columns of the training log.
  std::vector<std::pair<std::string, double>> values() const;
  /// The defined terms, in the order of values().
  std::vector<torch::Tensor*> tensors();
};

LossTerms rdpn_losses(const NetOutput& out, const LossTargets& targets, const ObjectTable& objects,
                      const LossWeights& weights);

/// The pose terms alone (rot, centroid, z; the others stay undefined), total = their weighted sum:
/// what the pose head trains on when it is trained alone (training/head_maps.h).
LossTerms pose_losses(const NetOutput& out, const LossTargets& targets, const ObjectTable& objects,
                      const LossWeights& weights);

/// mean |mask_map - mask| over all pixels (mask_map: NetOutput::mask).
torch::Tensor mask_l1_loss(const torch::Tensor& mask_map, const torch::Tensor& mask);
torch::Tensor region_ce_loss(const torch::Tensor& region_logit, const torch::Tensor& region,
                             const torch::Tensor& mask);
torch::Tensor masked_l1_loss(const torch::Tensor& pred, const torch::Tensor& target,
                             const torch::Tensor& mask);
/// r_pred, r_gt [B, 3, 3]; points [B, P, 3]; symmetries [B, S, 3, 3] (object frame).
/// The mean over points and axes (multiply by 3 for the per-point L1 norm).
torch::Tensor symmetric_pm_loss(const torch::Tensor& r_pred, const torch::Tensor& r_gt,
                                const torch::Tensor& points, const torch::Tensor& symmetries);

}  // namespace rdpn::train
