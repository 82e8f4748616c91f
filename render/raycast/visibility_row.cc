#include "render/raycast/visibility_row.h"

#include <cmath>

namespace rdpn {
namespace {

/// bop_toolkit's misc.depth_im_to_dist_im_fast for one pixel, in its order of operations.
double distance_of(double u, double v, double z, const Intrinsics& camera, double inv_fx,
                   double inv_fy) {
  const double x = (u - camera.cx) * z * inv_fx;
  const double y = (v - camera.cy) * z * inv_fy;
  return std::sqrt(x * x + y * y + z * z);
}

}  // namespace

// Compiled with -fno-math-errno (render/CMakeLists.txt): sqrt is then one instruction and the
// loop vectorises; its results (correctly rounded) are the same.
void bop19_visible_row(const Intrinsics& camera, int u0, int v, int count, const uint8_t* inside,
                       const float* z_model, const float* measured, float delta, uint8_t* out) {
  const double inv_fx = 1.0 / camera.fx, inv_fy = 1.0 / camera.fy;
  for (int k = 0; k < count; ++k) {  // branch-free: vectorised
    const double u = u0 + k;
    const float d_model = static_cast<float>(distance_of(u, v, z_model[k], camera, inv_fx, inv_fy));
    const float d_test = static_cast<float>(distance_of(u, v, measured[k], camera, inv_fx, inv_fy));
    const bool visible =
        (inside[k] != 0) & (z_model[k] > 0) & ((measured[k] == 0) | (d_model - d_test <= delta));
    out[k] = visible ? 255 : 0;
  }
}

}  // namespace rdpn
