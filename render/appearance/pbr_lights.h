#pragma once
// Internal to render/appearance: direct light in the PBR integrator. Point lights and the
// frame's area lights (AreaGeometry, pbr_frame.h) are evaluated at the surfaces of 16 lanes,
// with one shadow ray packet per light (and per area sample) when options.shadows is set.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "render/appearance/pbr_frame.h"
#include "render/appearance/pbr_renderer.h"
#include "render/appearance/pbr_surface.h"

namespace rdpn::pbr {

/// The area lights of `lighting` in float; emitters of zero area are left out.
std::vector<AreaGeometry> area_geometries(const Lighting& lighting);

/// The integral over the solid angle that `light` subtends at `org` of max(0, n . w), n unit:
/// Lambert's polygon formula on the light clipped to n's hemisphere (the unshadowed irradiance
/// of a unit-radiance emitter on a surface of normal n). Either side of the light (the caller
/// decides whether org sees the emitting side).
float clamped_cosine_integral(const AreaGeometry& light, const Eigen::Vector3f& org,
                              const Eigen::Vector3f& n);

/// A point of the rectangle `light` (light.rectangle) uniformly distributed in the solid angle
/// it subtends at `org`, from (a, b) in [0, 1)^2 (area-preserving: strata of (a, b) stay strata of
/// solid angle): target and the solid angle (sr). False where org is (nearly) in the light's
/// plane or the solid angle is too small for float accuracy (below 1e-3 sr): sample by area.
bool sample_rectangle_solid_angle(const AreaGeometry& light, const Eigen::Vector3f& org, float a,
                                  float b, Eigen::Vector3f& target, float& solid_angle);

// Direct light (point and area lights, with shadow rays) reflected towards wo by the surfaces of
// the lanes in `active`, times weight[lane], added to out[lane]. `keys`, `perm_seeds`, `sample`
// and `area_purpose` select the area light samples; area strata are (sample, k) of
// samples_per_pixel * area_light_samples.
void add_direct16(const FrameContext& frame, const Surface* surfaces, const bool* active,
                  const Eigen::Vector3f* weight, const uint64_t* keys, const uint32_t* perm_seeds,
                  int sample, uint64_t area_purpose, Eigen::Vector3f* out);

}  // namespace rdpn::pbr
