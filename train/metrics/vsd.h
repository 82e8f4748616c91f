#pragma once
// Visible Surface Discrepancy (BOP's VSD, bop_toolkit pose_error.vsd with the 'step' cost and
// the 'bop19' visibility). Depth maps are camera z in mm, row-major k.width x k.height, 0 = no
// value; distances are compared along each pixel's ray (pixel centre (u, v) at image
// coordinates (u, v), render/geometry/camera.h).
#include <vector>

#include "render/geometry/camera.h"
#include "render/geometry/pose.h"

namespace rdpn {
class LabelRenderer;
}

namespace rdpn::metrics {

struct VsdOptions {
  double delta_mm = 15;  // misalignment tolerance of the visibility test (bop: 15 mm)
  /// Misalignment tolerances: fractions of the diameter when normalised_by_diameter, else mm.
  /// Empty = BOP19's 0.05, 0.10, .., 0.50 (computed as numpy.arange does: 0.05 + i 0.05),
  /// times diameter_mm when not normalised (the same test either way).
  std::vector<double> taus;
  bool normalised_by_diameter = true;
};

/// The taus that `options` stands for (see VsdOptions::taus), in their unit.
std::vector<double> vsd_taus(const VsdOptions& options, double diameter_mm);

/// BOP's VSD for each tau of `options`: depth_test_mm is the test image's measured depth (mm,
/// row-major k.width x k.height, 0 = none). Renders the model `obj_id` alone at est and at gt
/// with `renderer` (the primary-ray pass of LabelRenderer::render, LabelRenderer::trace_primary:
/// depth as in labels.depth_mm), then vsd_from_depths. Throws rdpn::Error for a depth map of the
/// wrong size, bad intrinsics or an obj_id the renderer's database lacks.
std::vector<double> vsd(const LabelRenderer& renderer, int obj_id, const Pose& est, const Pose& gt,
                        const std::vector<float>& depth_test_mm, const Intrinsics& k,
                        double diameter_mm, const VsdOptions& options = {});

/// The same from already rendered depths (est and gt, mm, 0 = none): depths become distances
/// along the ray (bop depth_im_to_dist_im_fast: dist = depth |K^-1 (u, v, 1)|);
/// visib_gt = (d_gt - d_test <= delta or d_test == 0) and d_gt > 0;
/// visib_est = ((d_est - d_test <= delta or d_test == 0) and d_est > 0) or (visib_gt and d_est >
/// 0); over inter = visib_gt and visib_est, dists = |d_gt - d_est| (/ diameter when normalised);
/// error(tau) = (count(dists >= tau) + |union| - |inter|) / |union|; 1 for every tau when the
/// union is empty. Errors lie in [0, 1]. Computed in double (bop compares float32 differences
/// with delta: only a tie at exactly delta could differ). Throws rdpn::Error for maps whose size
/// is not k.width x k.height, negative or NaN depths, k without positive size and focal lengths,
/// a negative delta, or (when normalised) a diameter that is not positive.
std::vector<double> vsd_from_depths(const std::vector<float>& depth_est,
                                    const std::vector<float>& depth_gt,
                                    const std::vector<float>& depth_test, const Intrinsics& k,
                                    double diameter_mm, const VsdOptions& options = {});

}  // namespace rdpn::metrics
