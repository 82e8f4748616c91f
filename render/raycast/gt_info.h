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

/// The gt_info of every instance of a rendered frame:
/// - px_count_all, bbox_obj: the amodal silhouette on the enlarged canvas;
/// - px_count_valid: in-image silhouette pixels whose depth is > 0 in `depth_mm` (the measured
///   depth; pass the rendered depth for synthetic frames);
/// - px_count_visib, bbox_visib: pixels whose visible instance is this one (instance-id pass);
/// - visib_fract = px_count_visib / px_count_all (0 when px_count_all is 0).
std::vector<GtInfo> compute_gt_info(const RenderedFrame& frame, const std::vector<float>& depth_mm);

/// Visible masks of a frame, one per instance (CV_8U, 255 = visible): instance-id partition.
std::vector<cv::Mat> visible_masks(const LabelImage& labels, int instance_count);

}  // namespace rdpn
