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

// Direct light (point and area lights, with shadow rays) reflected towards wo by the surfaces of
// the lanes in `active`, times weight[lane], added to out[lane]. `keys`, `perm_seeds`, `sample`
// and `area_purpose` select the area light samples; area strata are (sample, k) of
// samples_per_pixel * area_light_samples.
void add_direct16(const FrameContext& frame, const Surface* surfaces, const bool* active,
                  const Eigen::Vector3f* weight, const uint64_t* keys, const uint32_t* perm_seeds,
                  int sample, uint64_t area_purpose, Eigen::Vector3f* out);

}  // namespace rdpn::pbr
