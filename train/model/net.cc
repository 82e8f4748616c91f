#include "train/model/net.h"

#include <limits>

#include "render/util/error.h"
#include "train/data/pose_encoding.h"
#include "train/model/flops.h"

namespace rdpn::train {
namespace nn = torch::nn;
namespace F = torch::nn::functional;

// ---- options ----

int NetOptions::pose_in_channels() const {
  int channels = 3;
  if (residual) channels += 3 + (region_attention ? anchors : 0);
  if (correspondences != Correspondences::k3d3d) channels += 2;
  if (correspondences != Correspondences::k2d3d) channels += 3;
  return channels;
}

NetOptions NetOptions::preset(const std::string& name) {
  NetOptions o;
  if (name == "paper") return o;
  if (name == "cpu") {
    o.input_size = 128;
    o.backbone_depth = 18;
    return o;
  }
  if (name == "tiny") {
    o.input_size = 64;
    o.backbone_depth = 18;
    o.backbone_width = 8;
    o.anchors = 8;
    o.fuse_rgb_channels = 16;
    o.fuse_channels = {16, 32, 32};
    o.decoder_channels = 32;
    o.decoder_conv_pairs = 1;
    o.pose_channels = 32;
    o.pose_groups = 8;
    o.pose_fc = {128, 64};
    return o;
  }
  throw_input_error("", "model.preset", "paper, cpu or tiny", name);
}

void NetOptions::validate(const std::string& where) const {
  if (input_size < 64 || input_size % 64 != 0)
    throw_input_error(where, "model.input_size", "a multiple of 64, at least 64",
                      std::to_string(input_size));
  if (backbone_width < 1) throw_input_error(where, "model.backbone_width", ">= 1", "");
  if (anchors < 1 || anchors > 256)
    throw_input_error(where, "model.anchors", "1 to 256", std::to_string(anchors));
  if (fuse_channels.empty())
    throw_input_error(where, "model.fuse_channels", "a non-empty list", "");
  if (pose_fc.empty()) throw_input_error(where, "model.pose_fc", "a non-empty list", "");
  if (pose_groups < 1 || pose_channels % pose_groups != 0)
    throw_input_error(where, "model.pose_groups", "a divisor of pose_channels",
                      std::to_string(pose_groups));
  if (decoder_conv_pairs < 0) throw_input_error(where, "model.decoder_conv_pairs", ">= 0", "");
}

Correspondences parse_correspondences(const std::string& text, const std::string& where) {
  if (text == "both") return Correspondences::kBoth;
  if (text == "2d3d") return Correspondences::k2d3d;
  if (text == "3d3d") return Correspondences::k3d3d;
  throw_input_error("", where, "both, 2d3d or 3d3d", text);
}

std::string to_string(Correspondences c) {
  return c == Correspondences::kBoth ? "both" : c == Correspondences::k2d3d ? "2d3d" : "3d3d";
}

// ---- network ----

RdpnNetImpl::RdpnNetImpl(const NetOptions& options) : options_(options) {
  options_.validate("");
  encoder_ =
      register_module("encoder", ResNetEncoder(options.backbone_depth, options.backbone_width));
  fuse_rgb_ = register_module(
      "fuse_rgb",
      nn::Conv2d(
          nn::Conv2dOptions(encoder_->out_channels(), options.fuse_rgb_channels, 1).bias(false)));
  fuse_rgb_bn_ = register_module("fuse_rgb_bn", nn::BatchNorm2d(options.fuse_rgb_channels));
  int channels = options.fuse_rgb_channels + 3;
  for (size_t i = 0; i < options.fuse_channels.size(); ++i) {
    const int out = options.fuse_channels[i];
    fuse_convs_.push_back(
        register_module("fuse_conv" + std::to_string(i),
                        nn::Conv2d(nn::Conv2dOptions(channels, out, 1).bias(false))));
    fuse_bns_.push_back(register_module("fuse_bn" + std::to_string(i), nn::BatchNorm2d(out)));
    channels = out;
  }
  channels *= 2;  // local + global max-pooled copy
  const int dec = options.decoder_channels;
  up_ = register_module("up", nn::ConvTranspose2d(nn::ConvTranspose2dOptions(channels, dec, 3)
                                                      .stride(2)
                                                      .padding(1)
                                                      .output_padding(1)
                                                      .bias(false)));
  up_bn_ = register_module("up_bn", nn::BatchNorm2d(dec));
  for (int i = 0; i < 2 * options.decoder_conv_pairs; ++i) {
    dec_convs_.push_back(
        register_module("dec_conv" + std::to_string(i),
                        nn::Conv2d(nn::Conv2dOptions(dec, dec, 3).padding(1).bias(false))));
    dec_bns_.push_back(register_module("dec_bn" + std::to_string(i), nn::BatchNorm2d(dec)));
  }
  head_ = register_module("head",
                          nn::Conv2d(nn::Conv2dOptions(dec, options.decoder_out_channels(), 1)));
  channels = options.pose_in_channels();
  for (int i = 0; i < 3; ++i) {
    pose_convs_.push_back(register_module(
        "pose_conv" + std::to_string(i),
        nn::Conv2d(nn::Conv2dOptions(channels, options.pose_channels, 3).stride(2).padding(1))));
    pose_gns_.push_back(register_module(
        "pose_gn" + std::to_string(i),
        nn::GroupNorm(nn::GroupNormOptions(options.pose_groups, options.pose_channels))));
    channels = options.pose_channels;
  }
  const int side = options.output_size() / 8;
  int features = channels * side * side;
  for (size_t i = 0; i < options.pose_fc.size(); ++i) {
    pose_fcs_.push_back(
        register_module("pose_fc" + std::to_string(i), nn::Linear(features, options.pose_fc[i])));
    features = options.pose_fc[i];
  }
  fc_rot_ = register_module("fc_rot", nn::Linear(features, 6));
  fc_site_ = register_module("fc_site", nn::Linear(features, 3));
  if (options.head_normal_init) init_pose_head();
}

void RdpnNetImpl::init_pose_head() {
  torch::NoGradGuard no_grad;
  const auto normal = [](const torch::Tensor& weight, const torch::Tensor& bias, double std) {
    weight.normal_(0.0, std);
    if (bias.defined()) bias.zero_();
  };
  for (auto& conv : pose_convs_) normal(conv->weight, conv->bias, 0.001);
  for (auto& fc : pose_fcs_) normal(fc->weight, fc->bias, 0.001);
  normal(fc_rot_->weight, fc_rot_->bias, 0.01);
  normal(fc_site_->weight, fc_site_->bias, 0.01);
}

std::vector<torch::Tensor> RdpnNetImpl::pose_head_parameters() const {
  std::vector<torch::Tensor> params;
  const auto add = [&](const torch::nn::Module& m) {
    for (const auto& p : m.parameters()) params.push_back(p);
  };
  for (const auto& conv : pose_convs_) add(*conv);
  for (const auto& gn : pose_gns_) add(*gn);
  for (const auto& fc : pose_fcs_) add(*fc);
  add(*fc_rot_);
  add(*fc_site_);
  return params;
}

torch::Tensor RdpnNetImpl::fuse(const torch::Tensor& rgb_features, const torch::Tensor& xyz) {
  auto x = F::interpolate(rgb_features, F::InterpolateFuncOptions()
                                            .size(std::vector<int64_t>{xyz.size(2), xyz.size(3)})
                                            .mode(torch::kBilinear)
                                            .align_corners(false));
  x = torch::relu(fuse_rgb_bn_(counted(fuse_rgb_, x)));
  x = torch::cat({x, xyz}, 1);
  for (size_t i = 0; i < fuse_convs_.size(); ++i)
    x = torch::relu(fuse_bns_[i](counted(fuse_convs_[i], x)));
  const auto global = x.amax({2, 3}, true);  // global max-pool, tiled back below
  return torch::cat({x, global.expand_as(x)}, 1);
}

torch::Tensor RdpnNetImpl::decode(const torch::Tensor& fused) {
  auto x = torch::relu(up_bn_(counted(up_, fused)));
  for (size_t i = 0; i < dec_convs_.size(); ++i)
    x = torch::relu(dec_bns_[i](counted(dec_convs_[i], x)));
  return counted(head_, x);
}

PoseMaps RdpnNetImpl::decoder_maps(const NetOutput& out) const {
  PoseMaps maps;
  maps.mask = out.mask_prob;
  maps.coordinates = out.coordinates;
  if (options_.residual) maps.region_prob = torch::softmax(out.region_logit.slice(1, 1), 1);
  return maps;
}

torch::Tensor RdpnNetImpl::argmax_anchor_coordinates(const PoseMaps& maps,
                                                     const NetInput& input) const {
  // Coordinates of the most probable anchor (classes 1..K; background excluded).
  const auto index = maps.region_prob.argmax(1);  // [B, m, m] in 0..K-1
  const int64_t b = index.size(0), m = index.size(1), k = input.anchors.size(1);
  const auto flat = index.view({b, m * m, 1}).expand({b, m * m, 3});
  RDPN_CHECK(k == options_.anchors) << "anchors " << k;
  return input.anchors.gather(1, flat).permute({0, 2, 1}).reshape({b, 3, m, m});
}

torch::Tensor RdpnNetImpl::pose_input(const PoseMaps& maps, const NetInput& input,
                                      const torch::Tensor& anchor_coordinates) const {
  std::vector<torch::Tensor> parts{maps.coordinates};
  if (options_.residual) {
    parts.push_back(anchor_coordinates);
    if (options_.region_attention) parts.push_back(maps.region_prob);
  }
  if (options_.correspondences != Correspondences::k3d3d) parts.push_back(input.uv);
  if (options_.correspondences != Correspondences::k2d3d) parts.push_back(input.xyz_out);
  auto x = torch::cat(parts, 1);
  if (options_.mask_attention) x = x * maps.mask;
  return x;
}

void RdpnNetImpl::predict_pose(const PoseMaps& maps, const NetInput& input, NetOutput* out) {
  const auto anchor_coordinates =
      options_.residual ? argmax_anchor_coordinates(maps, input) : torch::Tensor();
  auto x = pose_input(maps, input, anchor_coordinates);
  for (size_t i = 0; i < pose_convs_.size(); ++i) {
    x = pose_gns_[i](counted(pose_convs_[i], x));
    x = options_.head_relu ? torch::relu(x)
                           : F::leaky_relu(x, F::LeakyReLUFuncOptions().negative_slope(0.1));
  }
  x = x.flatten(1);
  for (auto& fc : pose_fcs_)
    x = F::leaky_relu(counted(fc, x), F::LeakyReLUFuncOptions().negative_slope(0.1));
  out->rot6d = counted(fc_rot_, x);
  out->site = counted(fc_site_, x);
  if (options_.site_z_from_depth) {
    const auto z =
        site_z_reference(maps, input, out->rot6d, anchor_coordinates).to(out->site.dtype());
    out->site =
        torch::cat({out->site.slice(1, 0, 2), out->site.slice(1, 2, 3) + z.unsqueeze(1)}, 1);
  }
}

torch::Tensor RdpnNetImpl::site_z_reference(const PoseMaps& maps, const NetInput& input,
                                            const torch::Tensor& rot6d,
                                            const torch::Tensor& anchor_coordinates) const {
  if (!options_.site_z_rotated) return visible_depth_median(maps.mask, input.xyz_out);
  torch::NoGradGuard no_grad;
  const auto coords = options_.residual ? anchor_coordinates + maps.coordinates : maps.coordinates;
  RDPN_CHECK(input.coord_frame.defined() && input.site_z_per_m.defined())
      << "model.site_z input_depth_rotated needs NetInput::coord_frame and site_z_per_m";
  return rotated_depth_median(maps.mask, input.xyz_out, coords, input.coord_frame,
                              input.site_z_per_m, rotation_from_6d(rot6d.to(torch::kFloat32)));
}

namespace {

// Per row of values [B, N], the median (the lower of the two middle values) of the entries where
// held [B, N] is true; 0 for a row with none.
torch::Tensor held_median(const torch::Tensor& values, const torch::Tensor& held) {
  const auto nan = torch::full_like(values, std::numeric_limits<float>::quiet_NaN());
  return torch::nan_to_num(std::get<0>(torch::where(held, values, nan).nanmedian(1)), 0.0);
}

// [B, N] the pixels both depth medians read: mask [B, 1, m, m] over 0.5, depth z [B, N] over 0.
torch::Tensor held_pixels(const torch::Tensor& mask, const torch::Tensor& z) {
  return (mask.flatten(1) > 0.5) & (z > 0);
}

}  // namespace

torch::Tensor visible_depth_median(const torch::Tensor& mask, const torch::Tensor& xyz) {
  torch::NoGradGuard no_grad;
  const auto z = xyz.select(1, 2).flatten(1).to(torch::kFloat32);
  return held_median(z, held_pixels(mask, z));
}

torch::Tensor rotated_depth_median(const torch::Tensor& mask, const torch::Tensor& xyz,
                                   const torch::Tensor& coords, const torch::Tensor& coord_frame,
                                   const torch::Tensor& site_z_per_m,
                                   const torch::Tensor& rot_allo) {
  torch::NoGradGuard no_grad;
  const auto camera = xyz.flatten(2).to(torch::kFloat32);  // [B, 3, N]
  const auto z = camera.select(1, 2);
  const auto held = held_pixels(mask, z);
  const auto safe_z = torch::where(held, z, torch::ones_like(z));
  const auto ray = torch::stack({held_median(camera.select(1, 0) / safe_z, held),
                                 held_median(camera.select(1, 1) / safe_z, held),
                                 torch::ones({camera.size(0)}, camera.options())},
                                1);
  const auto r_ego = torch::bmm(view_rotation(ray), rot_allo.to(torch::kFloat32));
  const auto frame = coord_frame.to(torch::kFloat32);
  const auto object_m =
      (frame.slice(1, 0, 3).unsqueeze(2) +
       frame.slice(1, 3, 6).unsqueeze(2) * coords.flatten(2).to(torch::kFloat32)) /
      1000.0;                                                                  // [B, 3, N]
  const auto rotated_z = (r_ego.select(1, 2).unsqueeze(2) * object_m).sum(1);  // [B, N]
  return held_median(z - site_z_per_m.to(torch::kFloat32).unsqueeze(1) * rotated_z, held);
}

void set_mask_maps(bool mask_raw, NetOutput* out) {
  if (!mask_raw) {
    out->mask = out->mask_prob = torch::sigmoid(out->mask_out);
    return;
  }
  out->mask = out->mask_out;
  // Min-max over each crop's map, as the official get_mask_prob (which adds no epsilon: a
  // constant map would divide by zero there; here it gives 0).
  const auto flat = out->mask_out.flatten(1);
  const auto low = std::get<0>(flat.min(1)).view({-1, 1, 1, 1});
  const auto high = std::get<0>(flat.max(1)).view({-1, 1, 1, 1});
  out->mask_prob = (out->mask_out - low) / (high - low).clamp_min(1e-12);
}

NetOutput RdpnNetImpl::forward(const NetInput& input) {
  const auto features = encoder_(input.rgb);
  const auto decoded = decode(fuse(features, input.xyz_fuse));
  NetOutput out;
  out.mask_out = decoded.slice(1, 0, 1);
  set_mask_maps(options_.mask_raw, &out);
  out.coordinates = decoded.slice(1, 1, 4);
  if (options_.residual) out.region_logit = decoded.slice(1, 4);
  predict_pose(decoder_maps(out), input, &out);
  return out;
}

int64_t parameter_count(RdpnNet& net) {
  int64_t count = 0;
  for (const auto& p : net->parameters()) count += p.numel();
  return count;
}

NetInput zero_input(const NetOptions& options, int batch) {
  const int64_t n = options.input_size, f = options.fuse_size(), m = options.output_size();
  NetInput input;
  input.rgb = torch::zeros({batch, 3, n, n});
  input.xyz_fuse = torch::zeros({batch, 3, f, f});
  input.xyz_out = torch::zeros({batch, 3, m, m});
  input.uv = torch::zeros({batch, 2, m, m});
  input.anchors = torch::zeros({batch, options.anchors, 3});
  input.coord_frame = torch::cat({torch::zeros({batch, 3}), torch::ones({batch, 3})}, 1);
  input.site_z_per_m = torch::ones({batch});
  return input;
}

NetInput input_to(const NetInput& input, const torch::Device& device) {
  const auto move = [&](const torch::Tensor& t) { return t.defined() ? t.to(device) : t; };
  NetInput moved;
  moved.rgb = move(input.rgb);
  moved.xyz_fuse = move(input.xyz_fuse);
  moved.xyz_out = move(input.xyz_out);
  moved.uv = move(input.uv);
  moved.anchors = move(input.anchors);
  moved.coord_frame = move(input.coord_frame);
  moved.site_z_per_m = move(input.site_z_per_m);
  return moved;
}

double forward_flops(RdpnNet& net) {
  const bool was_training = net->is_training();
  net->eval();
  double total = 0;
  {
    torch::NoGradGuard no_grad;
    FlopCounter counter(&total);
    net->forward(zero_input(net->options(), 1));
  }
  net->train(was_training);
  return total;
}

}  // namespace rdpn::train
