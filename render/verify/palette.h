#pragma once
// The one palette of the pictures rdpn-render draws (the verify report, the contact sheet of
// `preview`): the same anchor and the same instance have the same colour in every picture.
#include <opencv2/core.hpp>

namespace rdpn {

/// Colour (BGR) of anchor `anchor` (0-based: region value - 1). Hues follow the golden ratio, so
/// neighbouring anchors differ strongly; the value alternates every 7 anchors.
cv::Vec3b anchor_colour(int anchor);

/// Colour (BGR) of the instance with index `gt_id` in scene_gt.json, for overlays.
cv::Vec3b instance_colour(int gt_id);

}  // namespace rdpn
