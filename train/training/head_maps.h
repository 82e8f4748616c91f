#pragma once
// Exact geometric maps for training RDPN's pose predictor alone (the head phase of training).
//
// The pose predictor reads only geometric maps: the mask, the region probabilities, the
// coordinates of the most probable anchor, residuals (or object coordinates), UV and Cxyz64.
// The batch's own targets give them exactly (one ray per pixel centre, rendered or read from
// the label files); corruption that imitates the decoder's errors is applied on top, so that the
// head learns to read imperfect maps: noise on the coordinates, region flips to neighbouring
// anchors, outlier pixels, eroded, dilated and holed masks, soft region probabilities, noise on
// the camera depth. Every random draw comes from a generator seeded by (seed, step): the same
// maps for the same batch whatever the thread count.
#include <torch/torch.h>

#include <cstdint>

#include "train/data/object_table.h"
#include "train/model/net.h"
#include "train/training/losses.h"

namespace rdpn::train {

/// Strength of the corruption; each sample draws s ~ U(0, 1) and scales every "max" by it, so
/// the head also sees nearly exact maps. Units: coordinates in the network's normalised units
/// (object_table.h), Cxyz64 in its input units (metres, times side / n with xyz zoom).
struct HeadMapOptions {
  double coord_noise = 0.03;   // max std of Gaussian noise on residuals / coordinates
  double region_flip = 0.3;    // max share of visible pixels whose region moves to one of the
                               // three anchors nearest to it
  double outliers = 0.1;       // max share of visible pixels with random coordinates and region
  int mask_holes = 2;          // max rectangular holes (up to a third of the side) in the mask
  double mask_morph = 0.5;     // probability of a one-pixel erosion or dilation of the mask
  double confidence_min = 2;   // region logits: confidence x one-hot + N(0, 1), confidence
  double confidence_max = 10;  //   ~ U(min, max) per sample
  double xyz_noise = 0.002;    // max std of Gaussian noise on Cxyz64's z
  bool enabled = true;         // false: the exact maps (and a mask of exactly 0 / 1)
};

/// For each of the K anchors of each object, its three nearest other anchors: [n_obj, K, 3]
/// int64 (fewer than 4 anchors: the anchor itself fills the list).
torch::Tensor neighbour_anchors(const ObjectTable& objects);

/// The pose predictor's maps made from `targets` (mask, region, coord) and `input` (Cxyz64, which
/// may get depth noise: the returned input is a copy where it does), corrupted by `options`.
/// `neighbours` from neighbour_anchors(); `residual`: the targets hold residuals and regions.
struct HeadMaps {
  PoseMaps maps;
  NetInput input;
};
HeadMaps make_head_maps(const LossTargets& targets, const NetInput& input,
                        const torch::Tensor& neighbours, bool residual,
                        const HeadMapOptions& options, uint64_t seed, int64_t step);

}  // namespace rdpn::train
