#pragma once
// The RDPN network (DESIGN.md section 5):
//   ResNet encoder -> [B, 8w, n/32, n/32] -> upsampled x4 to n/8 (32 x 32 at n = 256)
//   xyz fusion at n/8: 1x1 conv to fuse_rgb_channels, concat xyz (3), 1x1 convs fuse_channels,
//     plus their global max-pool tiled back -> [B, 2 * fuse_channels.back(), n/8, n/8]
//   decoder: transposed conv (x2) to decoder_channels at n/4, decoder_conv_pairs x two 3x3 convs,
//     1x1 conv to 1 (mask logit) + 3 (residual or coordinates) + K + 1 (region logits)
//   pose predictor on [coordinates, argmax-anchor coordinates, region attention, UV, Cxyz64]
//     (each by the switches; optionally times the predicted mask): three 3x3 stride-2 convs with
//     GroupNorm, FCs, then 6 (allocentric 6D rotation) and 3 (SITE translation; its z optionally
//     an offset from the input's visible depth, NetOptions::site_z_from_depth, each pixel's depth
//     optionally moved to the origin's by the head's rotation, NetOptions::site_z_rotated).
#include <torch/torch.h>

#include "train/model/net_options.h"
#include "train/model/resnet.h"

namespace rdpn::train {

struct NetInput {
  torch::Tensor rgb;       // [B, 3, n, n]
  torch::Tensor xyz_fuse;  // [B, 3, n/8, n/8]
  torch::Tensor xyz_out;   // [B, 3, m, m] (Cxyz64)
  torch::Tensor uv;        // [B, 2, m, m]
  torch::Tensor anchors;   // [B, K, 3] normalised anchors of each sample's object (residual mode)
  // What turns the normalised coordinates back into millimetres (object_table.h): per sample
  // the object's bbox centre (columns 0-2) and per-axis scale (3-5), mm, object frame.
  torch::Tensor coord_frame;   // [B, 6]
  torch::Tensor site_z_per_m;  // [B] side / n: SITE z units per metre of depth (the crop's zoom)
};

/// `input` on `device` (undefined members stay undefined).
NetInput input_to(const NetInput& input, const torch::Device& device);

struct NetOutput {
  torch::Tensor mask_out;      // [B, 1, m, m] the mask channel as the decoder gives it
  torch::Tensor mask;          // [B, 1, m, m] the map the mask loss reads (NetOptions::mask_raw)
  torch::Tensor mask_prob;     // [B, 1, m, m] mask probability in [0, 1]: attention, fits
  torch::Tensor coordinates;   // [B, 3, m, m] residual (RDPN) or object coordinates (plain)
  torch::Tensor region_logit;  // [B, K + 1, m, m] (undefined in plain mode)
  torch::Tensor rot6d;         // [B, 6] allocentric
  torch::Tensor site;          // [B, 3]
};

/// What the pose predictor reads besides the network inputs: the decoder's maps, or exact
/// geometric maps when the head is trained alone (training/head_maps.h). Shapes at m x m.
struct PoseMaps {
  torch::Tensor mask;         // [B, 1, m, m] attention weight in [0, 1] (mask probability)
  torch::Tensor coordinates;  // [B, 3, m, m] residual (RDPN) or object coordinates (plain)
  torch::Tensor region_prob;  // [B, K, m, m] probabilities over the K anchors (residual mode)
};

/// The depth SITE's z starts from with NetOptions::site_z_from_depth: per crop, the median (the
/// lower of the two middle values) of xyz's z over the pixels where mask > 0.5 and z > 0; 0 for a
/// crop with none. mask [B, 1, m, m], xyz [B, 3, m, m] -> [B] (float32, no gradient).
torch::Tensor visible_depth_median(const torch::Tensor& mask, const torch::Tensor& xyz);

/// The depth SITE's z starts from with NetOptions::site_z_rotated: per crop, the median over the
/// same pixels as visible_depth_median of z(p) - site_z_per_m * (R_ego x(p))_z, each pixel's
/// depth moved to the object origin's by the rotation: x(p) = (centre + scale * coords(p)) / 1000
/// the pixel's object point in metres (coord_frame as NetInput's), R_ego = R_view(ray) rot_allo
/// with the ray (median x/z, median y/z, 1) of the held pixels standing in for the origin's
/// (pose_encoding.h's allocentric convention; off by the angle between the two rays, a few
/// degrees at most for a crop's visible surface). With exact maps and rotation the result is the
/// origin's SITE z up to that angle. mask [B, 1, m, m], xyz [B, 3, m, m] (SITE units: xyz_input
/// zoom, metres), coords [B, 3, m, m] normalised object coordinates, coord_frame [B, 6],
/// site_z_per_m [B], rot_allo [B, 3, 3] -> [B] (float32, no gradient; 0 for a crop with none).
torch::Tensor rotated_depth_median(const torch::Tensor& mask, const torch::Tensor& xyz,
                                   const torch::Tensor& coords, const torch::Tensor& coord_frame,
                                   const torch::Tensor& site_z_per_m,
                                   const torch::Tensor& rot_allo);

/// Sets out->mask and out->mask_prob from out->mask_out as NetOptions::mask_raw says.
void set_mask_maps(bool mask_raw, NetOutput* out);

class RdpnNetImpl : public torch::nn::Module {
 public:
  explicit RdpnNetImpl(const NetOptions& options);
  NetOutput forward(const NetInput& input);
  const NetOptions& options() const { return options_; }

  /// The pose predictor's maps read off the decoder's output (mask probability, softmax
  /// regions).
  PoseMaps decoder_maps(const NetOutput& out) const;
  /// The pose predictor alone: sets out->rot6d (allocentric 6D) and out->site from `maps` and
  /// the inputs' UV, Cxyz64 and anchors.
  void predict_pose(const PoseMaps& maps, const NetInput& input, NetOutput* out);
  /// The parameters of the pose predictor (its convolutions, GroupNorms and linear layers).
  std::vector<torch::Tensor> pose_head_parameters() const;

 private:
  torch::Tensor fuse(const torch::Tensor& rgb_features, const torch::Tensor& xyz);
  torch::Tensor decode(const torch::Tensor& fused);
  /// [B, C, m, m] what the head's convolutions read; anchor_coordinates as below (residual mode).
  torch::Tensor pose_input(const PoseMaps& maps, const NetInput& input,
                           const torch::Tensor& anchor_coordinates) const;
  /// [B, 3, m, m] coordinates of each pixel's most probable anchor (residual mode).
  torch::Tensor argmax_anchor_coordinates(const PoseMaps& maps, const NetInput& input) const;
  /// [B] the depth SITE's z is an offset from (NetOptions::site_z_from_depth); anchor_coordinates
  /// as argmax_anchor_coordinates gives them (residual mode; undefined otherwise).
  torch::Tensor site_z_reference(const PoseMaps& maps, const NetInput& input,
                                 const torch::Tensor& rot6d,
                                 const torch::Tensor& anchor_coordinates) const;
  void init_pose_head();

  NetOptions options_;
  ResNetEncoder encoder_{nullptr};
  torch::nn::Conv2d fuse_rgb_{nullptr};
  torch::nn::BatchNorm2d fuse_rgb_bn_{nullptr};
  std::vector<torch::nn::Conv2d> fuse_convs_;
  std::vector<torch::nn::BatchNorm2d> fuse_bns_;
  torch::nn::ConvTranspose2d up_{nullptr};
  torch::nn::BatchNorm2d up_bn_{nullptr};
  std::vector<torch::nn::Conv2d> dec_convs_;
  std::vector<torch::nn::BatchNorm2d> dec_bns_;
  torch::nn::Conv2d head_{nullptr};
  std::vector<torch::nn::Conv2d> pose_convs_;
  std::vector<torch::nn::GroupNorm> pose_gns_;
  std::vector<torch::nn::Linear> pose_fcs_;
  torch::nn::Linear fc_rot_{nullptr}, fc_site_{nullptr};
};
TORCH_MODULE(RdpnNet);

/// Number of parameters (weights and biases; BatchNorm running statistics not counted).
int64_t parameter_count(RdpnNet& net);
/// FLOPs of one forward pass per sample (2 x multiply-accumulates of convolutions and linear
/// layers), measured on a zero input of batch 1 in eval mode.
double forward_flops(RdpnNet& net);
/// A zero NetInput of batch `batch` for these options.
NetInput zero_input(const NetOptions& options, int batch);

}  // namespace rdpn::train
