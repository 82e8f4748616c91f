#include "train/training/head_maps.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>

#include "render/util/seeds.h"

namespace rdpn::train {
namespace F = torch::nn::functional;

torch::Tensor neighbour_anchors(const ObjectTable& objects) {
  const auto anchors = objects.anchors_norm;  // [n, K, 3]
  const int64_t k = anchors.size(1);
  const auto distance = torch::cdist(anchors, anchors);  // [n, K, K]
  const int64_t take = std::min<int64_t>(4, k);
  auto nearest = std::get<1>(distance.topk(take, 2, /*largest=*/false));  // self first
  nearest = nearest.slice(2, take > 1 ? 1 : 0);
  while (nearest.size(2) < 3) nearest = torch::cat({nearest, nearest.slice(2, 0, 1)}, 2);
  return nearest.slice(2, 0, 3).contiguous();
}

namespace {

// Per-sample values in [lo, hi): [B, 1, 1, 1].
torch::Tensor uniform(int64_t b, double lo, double hi, at::Generator& gen) {
  return torch::rand({b, 1, 1, 1}, gen) * (hi - lo) + lo;
}

// Rectangles of up to a third of the side, `count` per sample at most, as a [B, 1, m, m] keep-map.
torch::Tensor hole_keep_map(int64_t b, int64_t m, int count, const torch::Tensor& strength,
                            at::Generator& gen) {
  auto keep = torch::ones({b, 1, m, m});
  const auto coords = torch::arange(m, torch::kFloat32);
  const auto ys = coords.view({1, 1, m, 1}), xs = coords.view({1, 1, 1, m});
  for (int i = 0; i < count; ++i) {
    const auto active = (torch::rand({b, 1, 1, 1}, gen) < strength).to(torch::kFloat32);
    const auto cx = torch::rand({b, 1, 1, 1}, gen) * m, cy = torch::rand({b, 1, 1, 1}, gen) * m;
    const auto half_w = torch::rand({b, 1, 1, 1}, gen) * (m / 6.0);
    const auto half_h = torch::rand({b, 1, 1, 1}, gen) * (m / 6.0);
    const auto inside = ((xs - cx).abs() < half_w) & ((ys - cy).abs() < half_h);
    keep = keep * (1 - inside.to(torch::kFloat32) * active);
  }
  return keep;
}

torch::Tensor corrupt_mask(const torch::Tensor& mask, const HeadMapOptions& options,
                           const torch::Tensor& strength, at::Generator& gen) {
  const int64_t b = mask.size(0), m = mask.size(2);
  const auto pool = [](const torch::Tensor& x) {
    return F::max_pool2d(x, F::MaxPool2dFuncOptions(3).stride(1).padding(1));
  };
  const auto dilated = pool(mask), eroded = 1 - pool(1 - mask);
  const auto draw = torch::rand({b, 1, 1, 1}, gen);
  const auto dilate = (draw < options.mask_morph / 2).to(torch::kFloat32);
  const auto erode =
      ((draw >= options.mask_morph / 2) & (draw < options.mask_morph)).to(torch::kFloat32);
  auto out = mask * (1 - dilate - erode) + dilated * dilate + eroded * erode;
  if (options.mask_holes > 0) out = out * hole_keep_map(b, m, options.mask_holes, strength, gen);
  return out;
}

}  // namespace

HeadMaps make_head_maps(const LossTargets& targets, const NetInput& input,
                        const torch::Tensor& neighbours, bool residual,
                        const HeadMapOptions& options, uint64_t seed, int64_t step) {
  torch::NoGradGuard no_grad;
  HeadMaps out;
  out.input = input;
  const auto mask = targets.mask.to(torch::kCPU, torch::kFloat32);  // [B, 1, m, m]
  const auto coord = targets.coord.to(torch::kCPU);
  const int64_t b = mask.size(0), m = mask.size(2);
  const auto device = targets.mask.device();
  if (!options.enabled) {
    out.maps.mask = targets.mask.to(torch::kFloat32);
    out.maps.coordinates = targets.coord;
    if (residual) {
      const int64_t k = neighbours.size(1);
      const auto index = (targets.region - 1).clamp_min(0);
      out.maps.region_prob = F::one_hot(index, k).permute({0, 3, 1, 2}).to(torch::kFloat32);
    }
    return out;
  }
  at::Generator gen = at::detail::createCPUGenerator(seeds::head_map_corruption(seed, step));
  const auto strength = torch::rand({b, 1, 1, 1}, gen);  // s ~ U(0, 1) per sample

  // Mask: morphology and holes, then soft values a decoder would give.
  const auto visible = mask;
  const auto corrupted = corrupt_mask(mask, options, strength, gen);
  const auto soft = corrupted * (1 - 0.3 * torch::rand({b, 1, m, m}, gen)) +
                    (1 - corrupted) * 0.1 * torch::rand({b, 1, m, m}, gen);

  // Coordinates: noise inside, outliers inside, arbitrary values where the mask was dilated.
  const auto noise = torch::randn({b, 3, m, m}, gen) * (strength * options.coord_noise);
  const auto outlier =
      (torch::rand({b, 1, m, m}, gen) < strength * options.outliers).to(torch::kFloat32) * visible;
  const auto random_coord = torch::randn({b, 3, m, m}, gen) * 0.3;
  const auto inside = visible * (1 - outlier);
  auto coordinates = (coord + noise) * inside + random_coord * (1 - inside);
  out.maps.mask = soft.to(device);
  out.maps.coordinates = coordinates.to(device);

  if (residual) {
    const int64_t k = neighbours.size(1);
    const auto rows = targets.obj_row.to(torch::kCPU);
    auto region = (targets.region.to(torch::kCPU) - 1).clamp_min(0);  // [B, m, m] 0..K-1
    // Flips to one of the three nearest anchors.
    const auto table = neighbours.index_select(0, rows).view({b, k * 3});  // [B, K * 3]
    const auto pick = torch::randint(0, 3, {b, m, m}, gen, torch::kLong);
    const auto flipped = table.gather(1, (region * 3 + pick).view({b, m * m})).view({b, m, m});
    const auto flip = torch::rand({b, m, m}, gen) < strength.view({b, 1, 1}) * options.region_flip;
    region = torch::where(flip, flipped, region);
    // Outliers and pixels outside the visible mask: any anchor.
    const auto any = torch::randint(0, k, {b, m, m}, gen, torch::kLong);
    region = torch::where(inside.squeeze(1) > 0.5, region, any);
    const auto confidence =
        uniform(b, options.confidence_min, options.confidence_max, gen).view({b, 1, 1, 1});
    const auto logits =
        F::one_hot(region, k).permute({0, 3, 1, 2}).to(torch::kFloat32) * confidence +
        torch::randn({b, k, m, m}, gen);
    out.maps.region_prob = torch::softmax(logits, 1).to(device);
  }

  // Camera depth noise on Cxyz64's z, where there is depth.
  auto xyz = input.xyz_out.to(torch::kCPU).clone();
  auto z = xyz.select(1, 2);
  const auto has_depth = (z != 0).to(torch::kFloat32);
  z.add_(torch::randn({b, m, m}, gen) * strength.view({b, 1, 1}) * options.xyz_noise * has_depth);
  out.input.xyz_out = xyz.to(device);
  return out;
}

}  // namespace rdpn::train
