#include "train/training/losses.h"

#include "train/data/pose_encoding.h"

namespace rdpn::train {
namespace F = torch::nn::functional;

std::vector<std::pair<std::string, double>> LossTerms::values() const {
  std::vector<std::pair<std::string, double>> out;
  const auto add = [&](const char* name, const torch::Tensor& t) {
    if (t.defined()) out.emplace_back(name, t.item<double>());
  };
  add("mask", mask);
  add("region", region);
  add("coord", coord);
  add("rot", rot);
  add("centroid", centroid);
  add("z", z);
  add("total", total);
  return out;
}

std::vector<torch::Tensor*> LossTerms::tensors() {
  std::vector<torch::Tensor*> out;
  for (torch::Tensor* t : {&mask, &region, &coord, &rot, &centroid, &z, &total}) {
    if (t->defined()) out.push_back(t);
  }
  return out;
}

torch::Tensor mask_l1_loss(const torch::Tensor& mask_map, const torch::Tensor& mask) {
  return (mask_map - mask).abs().mean();
}

torch::Tensor region_ce_loss(const torch::Tensor& region_logit, const torch::Tensor& region,
                             const torch::Tensor& mask) {
  const auto ce = F::cross_entropy(
      region_logit, region, F::CrossEntropyFuncOptions().reduction(torch::kNone));  // [B, m, m]
  const auto visible = mask.squeeze(1);
  return (ce * visible).sum() / visible.sum().clamp_min(1.0);
}

torch::Tensor masked_l1_loss(const torch::Tensor& pred, const torch::Tensor& target,
                             const torch::Tensor& mask) {
  return ((pred - target).abs() * mask).sum() / mask.sum().clamp_min(1.0);
}

torch::Tensor symmetric_pm_loss(const torch::Tensor& r_pred, const torch::Tensor& r_gt,
                                const torch::Tensor& points, const torch::Tensor& symmetries) {
  const auto pred_points = torch::matmul(points, r_pred.transpose(1, 2));  // [B, P, 3]
  torch::Tensor r_sym;
  {
    torch::NoGradGuard no_grad;
    const auto candidates = torch::matmul(r_gt.unsqueeze(1), symmetries);  // [B, S, 3, 3]
    // The closest symmetric ground truth is chosen on at most kChoicePoints points spread over
    // the P (every stride-th): [B, S, P, 3] for every candidate is most of a large batch's time.
    constexpr int64_t kChoicePoints = 256;
    const int64_t p = points.size(1), stride = (p + kChoicePoints - 1) / kChoicePoints;
    const auto some = points.slice(1, 0, p, stride);
    const auto candidate_points =
        torch::matmul(some.unsqueeze(1), candidates.transpose(2, 3));  // [B, S, P', 3]
    const auto distance =
        (candidate_points - pred_points.detach().slice(1, 0, p, stride).unsqueeze(1))
            .abs()
            .mean({2, 3});  // [B, S]
    const auto best = distance.argmin(1);
    r_sym = candidates.index({torch::arange(r_gt.size(0)), best});  // [B, 3, 3]
  }
  const auto gt_points = torch::matmul(points, r_sym.transpose(1, 2));
  return (pred_points - gt_points).abs().mean();
}

LossTerms pose_losses(const NetOutput& out, const LossTargets& targets, const ObjectTable& objects,
                      const LossWeights& weights) {
  LossTerms terms;
  const auto device = out.rot6d.device();
  const auto rows = targets.obj_row.to(objects.points.device());
  terms.rot = symmetric_pm_loss(rotation_from_6d(out.rot6d), targets.rot_allo,
                                objects.points.index_select(0, rows).to(device),
                                objects.symmetries.index_select(0, rows).to(device));
  if (weights.rot_sum_xyz) terms.rot = terms.rot * 3.0;
  terms.centroid = (out.site.slice(1, 0, 2) - targets.site.slice(1, 0, 2)).abs().mean();
  terms.z = (out.site.select(1, 2) - targets.site.select(1, 2)).abs().mean();
  terms.total = weights.rot * terms.rot + weights.centroid * terms.centroid + weights.z * terms.z;
  return terms;
}

LossTerms rdpn_losses(const NetOutput& out, const LossTargets& targets, const ObjectTable& objects,
                      const LossWeights& weights) {
  LossTerms terms = pose_losses(out, targets, objects, weights);
  terms.mask = mask_l1_loss(out.mask, targets.mask);
  if (out.region_logit.defined())
    terms.region = region_ce_loss(out.region_logit, targets.region, targets.mask);
  terms.coord = masked_l1_loss(out.coordinates, targets.coord, targets.mask);
  terms.total = terms.total + weights.mask * terms.mask + weights.coord * terms.coord;
  if (terms.region.defined()) terms.total = terms.total + weights.region * terms.region;
  return terms;
}

}  // namespace rdpn::train
