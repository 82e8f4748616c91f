#pragma once
// Internal to render/appearance: the BRDF of a Surface (pbr_surface.h), GGX microfacet specular
// (height-correlated Smith visibility, Schlick Fresnel with Filament's F90) plus Lambert diffuse.
// Directions unit, camera frame; wi points away from the surface, towards the light.
#include <Eigen/Core>

#include "render/appearance/pbr_surface.h"

namespace rdpn::pbr {

// BRDF times cos(n, wi) for unit wi; zero below the geometric or shading horizon.
Eigen::Vector3f brdf_cos(const Surface& s, const Eigen::Vector3f& wi);

// brdf_cos split into its Lambert and GGX parts (diffuse + specular = brdf_cos).
struct BrdfCos {
  Eigen::Vector3f diffuse = Eigen::Vector3f::Zero(), specular = Eigen::Vector3f::Zero();
  bool zero() const { return diffuse.isZero() && specular.isZero(); }
};
BrdfCos brdf_cos_parts(const Surface& s, const Eigen::Vector3f& wi);

// Whether the surface has a specular lobe (f90 > 0) narrow enough (GGX alpha below 0.3, i.e.
// roughness below 0.55) that sampling the lobe finds a light's highlight better than sampling
// the light: where multiple importance sampling pays for its extra shadow ray.
inline bool has_glossy_lobe(const Surface& s) {
  return s.f90 > 0.f && s.alpha < 0.3f;
}

// A direction wi reflected about a half vector drawn from GGX's distribution of normals visible
// from wo (Heitz 2018), around the shading normal, from (u1, u2) in [0, 1)^2. Unit; may lie
// below the horizon (brdf_cos is zero there).
Eigen::Vector3f sample_ggx_reflection(const Surface& s, float u1, float u2);

// The density (per steradian) with which sample_ggx_reflection draws wi: G1(wo) D(h) / (4 n.wo).
float ggx_reflection_pdf(const Surface& s, const Eigen::Vector3f& wi);

// Directional albedo of the specular lobe under uniform light (Karis' analytic fit of the
// split-sum table), for the environment term.
Eigen::Vector3f specular_albedo(const Surface& s);

}  // namespace rdpn::pbr
