#pragma once
// bop_toolkit's "bop19" visibility test (visibility.estimate_visib_mask, mode "bop19") for one
// row of pixels, in its order of floating-point operations, so that the masks are the same.
#include <cstdint>

#include "render/geometry/camera.h"

namespace rdpn {

/// Pixels (u0 + k, v) for k in [0, count): out[k] = 255 where inside[k] != 0, the model depth
/// z_model[k] > 0 and either the measured depth measured[k] == 0 or d_model - d_test <= delta,
/// else 0. Depths are camera z in mm; d_* are float32 of the distance from the camera centre
/// computed in double (misc.depth_im_to_dist_im_fast); delta in mm.
void bop19_visible_row(const Intrinsics& camera, int u0, int v, int count, const uint8_t* inside,
                       const float* z_model, const float* measured, float delta, uint8_t* out);

}  // namespace rdpn
