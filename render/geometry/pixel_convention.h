#pragma once
// Where a pixel's sample lies in the image, for the files that BOP tools read back (mask/,
// mask_visib/, scene_gt_info.json):
//   - kOpenCv (the project's convention, DESIGN.md; OpenCV's and bop_toolkit's own
//     misc.project_pts): pixel (u, v) samples image coordinates (u, v);
//   - kBopToolkit (bop_toolkit's OpenGL renderer, renderer_vispy, which its calc_gt_info.py and
//     calc_gt_masks.py use): pixel (u, v) samples (u + 0.5, v + 0.5).
// Label files, RGB and depth always follow kOpenCv.
#include <string>

#include "render/geometry/camera.h"

namespace rdpn {

enum class PixelConvention { kOpenCv, kBopToolkit };

/// "opencv", "bop-toolkit"; throws rdpn::Error naming `where` for anything else.
PixelConvention parse_pixel_convention(const std::string& text, const std::string& where);
const char* pixel_convention_name(PixelConvention convention);

/// The camera whose pixel centres (kOpenCv rays through (u, v)) are the samples of `camera`'s
/// pixels under `convention`: `camera` itself for kOpenCv; the principal point moved by
/// (-0.5, -0.5) px for kBopToolkit, since (u + 0.5 - cx) = (u - (cx - 0.5)).
Intrinsics sampling_camera(const Intrinsics& camera, PixelConvention convention);

}  // namespace rdpn
