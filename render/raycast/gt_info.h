#pragma once
// scene_gt_info.json entries exactly as bop_toolkit's calc_gt_info.py defines them.
#include <opencv2/core.hpp>
#include <vector>

#include "render/io/bop_io.h"
#include "render/raycast/label_renderer.h"

namespace rdpn {

/// (x, y, w, h) with w = max - min, h = max - min of the non-zero pixels of an 8-bit mask,
/// offset by (x0, y0); (-1, -1, -1, -1) when the mask is empty.
std::array<int, 4> mask_bbox(const cv::Mat& mask, int x0 = 0, int y0 = 0);

/// The gt_info of every instance of a frame of width x height from its amodal silhouettes and
/// `visible` masks (one per instance, CV_8U, non-zero = visible):
/// - px_count_all: the amodal silhouette on the enlarged canvas;
/// - bbox_obj: its box, or (-1, -1, -1, -1) when no pixel is visible (calc_gt_info.py's rule);
/// - px_count_valid: in-image silhouette pixels whose depth is > 0 in `depth_mm` (the depth PNG;
///   the rendered depth where there is none);
/// - px_count_visib, bbox_visib: the visible mask's pixels and box;
/// - visib_fract = px_count_visib / px_count_all (0 when px_count_all is 0).
/// The reference of the one-pass frame_gt_info (dataset/visibility_masks.h).
std::vector<GtInfo> compute_gt_info(const std::vector<AmodalSilhouette>& amodal,
                                    const std::vector<cv::Mat>& visible,
                                    const std::vector<float>& depth_mm, int width, int height);

/// compute_gt_info with the instance-id partition masks (visible_masks below) of `frame`.
std::vector<GtInfo> compute_gt_info(const RenderedFrame& frame, const std::vector<float>& depth_mm);

/// Visible masks of a frame, one per instance (CV_8U, 255 = visible): instance-id partition.
std::vector<cv::Mat> visible_masks(const LabelImage& labels, int instance_count);

}  // namespace rdpn
