#pragma once
// Every size and switch of the RDPN network (DESIGN.md section 5), with the presets.
#include <string>
#include <vector>

namespace rdpn::train {

/// Which correspondences the pose predictor sees besides the predicted object coordinates:
/// 2D-3D (the UV map), 3D-3D (Cxyz64, the camera xyz map) or both (the paper's default).
enum class Correspondences { kBoth, k2d3d, k3d3d };

struct NetOptions {
  int input_size = 256;     // n: crop size; fusion at n/8, decoder output at n/4
  int backbone_depth = 34;  // ResNet-18 or ResNet-34, trained from scratch
  int backbone_width = 64;  // channels of the first stage (64 in ResNet; 512 at the end)
  int anchors = 32;         // K
  bool residual = true;     // anchors + residual (RDPN) vs plain object coordinates (ablation)
  bool k_crop = true;       // camera xyz with K_crop (RDPN) vs K_org (ablation); a data switch
  Correspondences correspondences = Correspondences::kBoth;
  bool mask_attention = true;    // pose-predictor input multiplied by the predicted mask
  bool region_attention = true;  // region softmax over the K anchors as pose-predictor input
  int fuse_rgb_channels = 64;    // 1x1 conv of the RGB features before the xyz concatenation
  std::vector<int> fuse_channels{128, 256, 512};  // PointNet-like 1x1 convs on [rgb64, xyz]
  int decoder_channels = 256;
  int decoder_conv_pairs = 3;
  int pose_channels = 128;  // three 3x3 stride-2 convs, GroupNorm
  int pose_groups = 32;
  std::vector<int> pose_fc{1024, 256};
  // The official code's pose head (core/gdrn_modeling/models/conv_pnp_net.py): ReLU after each
  // GroupNorm (false: LeakyReLU 0.1) and normal initialisation, std 0.001 for the convolutions
  // and hidden linear layers, 0.01 for the rotation and translation outputs, zero biases (false:
  // LibTorch's default initialisation).
  // Defaults: the project's earlier choices, which measured better in the overfit test
  // (train/README.md, "The head phase").
  bool head_relu = false;
  bool head_normal_init = false;
  // The mask map. false (the project's): the mask channel is a logit, its sigmoid the mask map
  // that the L1 loss compares with the visible mask and the probability the pose head's
  // attention and the fits read. true (the official code's MASK_LOSS_TYPE "L1",
  // core/gdrn_modeling/models/model_utils.py get_mask_prob): the raw channel itself is the mask
  // map of the L1 loss, and the probability is that map min-max normalised over each crop.
  bool mask_raw = false;
  // SITE's z (model.site_z). false ("regressed", GDR-Net's and the official code's): the head
  // regresses t_z_m / (n / side) outright. true ("input_depth", the project's): the head regresses
  // an offset from the median z of the camera xyz map (Cxyz64) over the pixels its mask map holds
  // (> 0.5) that have a depth, which with model.xyz_input zoom is in SITE's z units; the depth is
  // then read off the input, the head learns only the surface-to-origin offset.
  bool site_z_from_depth = false;
  // With site_z_from_depth ("input_depth_rotated", the project's): each held pixel's depth is
  // first moved to the object origin's depth by the head's own rotation and the pixel's object
  // coordinates (rotated_depth_median in net.h), so the offset left to the head is what the
  // rotation and the maps do not explain, instead of the whole view-dependent surface-to-origin
  // offset.
  bool site_z_rotated = false;

  int fuse_size() const { return input_size / 8; }
  int output_size() const { return input_size / 4; }
  /// Region logits: K + 1 in residual mode (class 0 = background), none in plain mode.
  int region_channels() const { return residual ? anchors + 1 : 0; }
  /// Decoder output: 1 (mask) + 3 (residual or coordinates) + region_channels().
  int decoder_out_channels() const { return 4 + region_channels(); }
  /// Pose predictor input: coordinates (3) [+ argmax-anchor coordinates (3) + region attention
  /// (K)] [+ UV (2)] [+ Cxyz64 (3)].
  int pose_in_channels() const;

  /// "paper": input 256, ResNet-34, K = 32. "cpu": input 128, ResNet-18, K = 32. "tiny": input
  /// 64, a narrow ResNet-18 for tests. Throws rdpn::Error for another name.
  static NetOptions preset(const std::string& name);
  /// Throws rdpn::Error naming `where` for inconsistent sizes.
  void validate(const std::string& where) const;
};

Correspondences parse_correspondences(const std::string& text, const std::string& where);
std::string to_string(Correspondences c);

}  // namespace rdpn::train
