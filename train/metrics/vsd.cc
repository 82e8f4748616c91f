#include "train/metrics/vsd.h"

#include <cmath>
#include <string>

#include "render/raycast/label_renderer.h"
#include "render/util/error.h"

namespace rdpn::metrics {
namespace {

constexpr const char* kWhere = "VSD";

void check_intrinsics(const Intrinsics& k) {
  if (k.width <= 0 || k.height <= 0) {
    throw_input_error(kWhere, "intrinsics", "a positive image size",
                      std::to_string(k.width) + " x " + std::to_string(k.height));
  }
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.fx) || !std::isfinite(k.fy)) {
    throw_input_error(kWhere, "intrinsics", "positive focal lengths",
                      "fx = " + std::to_string(k.fx) + ", fy = " + std::to_string(k.fy));
  }
}

/// Throws unless `depth` is a valid width x height map (mm, >= 0).
void check_depth(const std::vector<float>& depth, const Intrinsics& k, const std::string& name) {
  const size_t expected = static_cast<size_t>(k.width) * static_cast<size_t>(k.height);
  if (depth.size() != expected) {
    throw_input_error(kWhere, name,
                      std::to_string(expected) + " values (" + std::to_string(k.width) + " x " +
                          std::to_string(k.height) + ")",
                      std::to_string(depth.size()) + " values");
  }
  for (size_t i = 0; i < depth.size(); ++i) {
    if (!(depth[i] >= 0)) {
      throw_input_error(kWhere, name + " at pixel " + std::to_string(i),
                        "a depth >= 0 (mm, 0 = none)", std::to_string(depth[i]));
    }
  }
}

void check_options(const VsdOptions& options, double diameter_mm) {
  if (!(options.delta_mm >= 0) || !std::isfinite(options.delta_mm)) {
    throw_input_error(kWhere, "delta", "a finite misalignment tolerance >= 0 (mm)",
                      std::to_string(options.delta_mm));
  }
  if (options.normalised_by_diameter && (!(diameter_mm > 0) || !std::isfinite(diameter_mm))) {
    throw_input_error(kWhere, "diameter", "a positive object diameter (mm)",
                      std::to_string(diameter_mm));
  }
}

/// Pixel counts and per-pixel distance differences of the visibility masks.
struct VisibleOverlap {
  size_t union_count = 0;
  size_t inter_count = 0;
  std::vector<double> dists;  // |d_gt - d_est| over the intersection (mm, or / diameter)
};

VisibleOverlap visible_overlap(const std::vector<float>& depth_est,
                               const std::vector<float>& depth_gt,
                               const std::vector<float>& depth_test, const Intrinsics& k,
                               double delta_mm, double scale) {
  VisibleOverlap overlap;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const size_t i = static_cast<size_t>(v) * k.width + u;
      if (depth_gt[i] == 0 && depth_est[i] == 0) continue;  // in neither mask
      const double ray = k.ray_direction_z1(u, v).norm();   // depth -> distance along the ray
      const double d_test = depth_test[i] * ray;
      const double d_gt = depth_gt[i] * ray;
      const double d_est = depth_est[i] * ray;
      const bool visib_gt = (d_gt - d_test <= delta_mm || d_test == 0) && d_gt > 0;
      const bool visib_est =
          ((d_est - d_test <= delta_mm || d_test == 0) && d_est > 0) || (visib_gt && d_est > 0);
      if (!visib_gt && !visib_est) continue;
      ++overlap.union_count;
      if (visib_gt && visib_est) {
        ++overlap.inter_count;
        overlap.dists.push_back(std::abs(d_gt - d_est) / scale);
      }
    }
  }
  return overlap;
}

std::vector<float> render_depth(const LabelRenderer& renderer, int obj_id, const Pose& pose,
                                const Intrinsics& k) {
  const std::vector<RayHit> hits = renderer.trace_primary(k, {GtInstance{obj_id, pose}});
  std::vector<float> depth(hits.size());
  for (size_t i = 0; i < hits.size(); ++i) depth[i] = hits[i].hit() ? hits[i].depth_mm : 0.f;
  return depth;
}

}  // namespace

std::vector<double> vsd_taus(const VsdOptions& options, double diameter_mm) {
  if (!options.taus.empty()) return options.taus;
  std::vector<double> taus;
  for (int i = 0; i < 10; ++i) {
    const double fraction = 0.05 + i * 0.05;
    taus.push_back(options.normalised_by_diameter ? fraction : fraction * diameter_mm);
  }
  return taus;
}

std::vector<double> vsd(const LabelRenderer& renderer, int obj_id, const Pose& est, const Pose& gt,
                        const std::vector<float>& depth_test_mm, const Intrinsics& k,
                        double diameter_mm, const VsdOptions& options) {
  check_intrinsics(k);
  check_depth(depth_test_mm, k, "depth_test");  // before the renders
  check_options(options, diameter_mm);
  return vsd_from_depths(render_depth(renderer, obj_id, est, k),
                         render_depth(renderer, obj_id, gt, k), depth_test_mm, k, diameter_mm,
                         options);
}

std::vector<double> vsd_from_depths(const std::vector<float>& depth_est,
                                    const std::vector<float>& depth_gt,
                                    const std::vector<float>& depth_test, const Intrinsics& k,
                                    double diameter_mm, const VsdOptions& options) {
  check_intrinsics(k);
  check_depth(depth_est, k, "depth_est");
  check_depth(depth_gt, k, "depth_gt");
  check_depth(depth_test, k, "depth_test");
  check_options(options, diameter_mm);

  const std::vector<double> taus = vsd_taus(options, diameter_mm);
  const double scale = options.normalised_by_diameter ? diameter_mm : 1.0;
  const VisibleOverlap overlap =
      visible_overlap(depth_est, depth_gt, depth_test, k, options.delta_mm, scale);
  if (overlap.union_count == 0) return std::vector<double>(taus.size(), 1.0);

  const size_t complement = overlap.union_count - overlap.inter_count;
  std::vector<double> errors;
  errors.reserve(taus.size());
  for (double tau : taus) {
    size_t costs = 0;
    for (double d : overlap.dists) costs += d >= tau ? 1 : 0;
    errors.push_back(static_cast<double>(costs + complement) /
                     static_cast<double>(overlap.union_count));
  }
  return errors;
}

}  // namespace rdpn::metrics
