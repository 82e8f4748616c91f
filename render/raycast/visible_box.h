#pragma once
// The bounding rectangle of one instance's visible pixels, found without tracing most of them.
#include <opencv2/core.hpp>

#include "render/geometry/camera.h"
#include "render/raycast/ray_caster.h"

namespace rdpn {

/// The image rectangle (x, y, width, height as cv::boundingRect; image coordinates) of the pixels
/// of `rect` whose primary ray in `scene` first hits scene instance `instance`; empty if none.
/// `rect` must start at multiples of 4 (the tracer's 4 x 4 packets of the whole image): each
/// traced pixel then gets the hit of the whole image's trace, and the result is the bounding
/// rectangle of the label pass's pixels of that instance inside `rect`, exactly. Traced from the
/// outside in: 4-row bands from the top and from the bottom until one shows the instance, then
/// block columns from the left and from the right within those rows; the inside of the box, most
/// of a whole trace's work, is not traced. Its traces are small: for callers that run many at once.
cv::Rect visible_box(const FrameScene& scene, const Intrinsics& camera, const PixelRect& rect,
                     int instance);

}  // namespace rdpn
