#pragma once
// Internal to render/appearance: the BRDF of a Surface (pbr_surface.h), GGX microfacet specular
// (height-correlated Smith visibility, Schlick Fresnel with Filament's F90) plus Lambert diffuse.
// Directions unit, camera frame; wi points away from the surface, towards the light.
#include <Eigen/Core>

#include "render/appearance/pbr_surface.h"

namespace rdpn::pbr {

// BRDF times cos(n, wi) for unit wi; zero below the geometric or shading horizon.
Eigen::Vector3f brdf_cos(const Surface& s, const Eigen::Vector3f& wi);

// Directional albedo of the specular lobe under uniform light (Karis' analytic fit of the
// split-sum table), for the environment term.
Eigen::Vector3f specular_albedo(const Surface& s);

}  // namespace rdpn::pbr
