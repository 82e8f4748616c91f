#pragma once
// Simple shading of a frame's primary hits into an RGB image: the models' vertex colours under a
// head light and a fixed key light (Lambert) with an ambient term, over a procedural
// background. It is a real image of the scene (same hits as the labels, one ray per pixel); the
// PBR-like renderer is a separate component.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "render/io/bop_io.h"
#include "render/raycast/label_renderer.h"

namespace rdpn {

/// CV_8UC3 image in OpenCV's BGR order, gamma-encoded (sRGB-like 1/2.2). The background pattern
/// depends only on `background_seed`.
cv::Mat shade_simple(const LabelRenderer& renderer, const Intrinsics& camera,
                     const std::vector<GtInstance>& instances, const std::vector<RayHit>& hits,
                     uint64_t background_seed, const std::vector<ExtraInstance>& extras = {});

}  // namespace rdpn
