#pragma once
// Named cameras for recipes, and intrinsics resampled to another image size.
#include <string>

#include "render/geometry/camera.h"

namespace rdpn {

/// Intrinsics presets: "lm" and "lmo" (Primesense, 640 x 480), "ycbv" (640 x 480). Throws
/// rdpn::Error naming `where` for another name.
Intrinsics intrinsics_preset(const std::string& name, const std::string& where);

/// The intrinsics resampled to width x height (pixel-centre convention: a pixel centre u maps to
/// (u + 0.5) * s - 0.5).
Intrinsics resize_intrinsics(const Intrinsics& k, int width, int height);

}  // namespace rdpn
