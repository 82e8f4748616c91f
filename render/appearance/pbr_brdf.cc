// The BRDF (pbr_brdf.h): GGX specular plus Lambert diffuse, and the specular lobe's directional
// albedo for the environment term.
#include "render/appearance/pbr_brdf.h"

#include <algorithm>
#include <cmath>

namespace rdpn::pbr {
namespace {

constexpr float kPi = 3.14159265358979f;

}  // namespace

Eigen::Vector3f brdf_cos(const Surface& s, const Eigen::Vector3f& wi) {
  const float nl = s.ns.dot(wi);
  if (nl <= 0.f || s.ng.dot(wi) <= 0.f) return Eigen::Vector3f::Zero();
  const float nv = std::max(s.ns.dot(s.wo), 1e-4f);
  Eigen::Vector3f result = s.diffuse * (1.f / kPi);
  if (s.f90 > 0.f) {
    const Eigen::Vector3f h = (wi + s.wo).normalized();
    const float nh = std::max(s.ns.dot(h), 0.f);
    const float vh = std::max(s.wo.dot(h), 0.f);
    const float a2 = s.alpha * s.alpha;
    const float d_denom = nh * nh * (a2 - 1.f) + 1.f;
    const float d = a2 / (kPi * d_denom * d_denom);
    // Height-correlated Smith visibility V = G / (4 nl nv).
    const float gv = nl * std::sqrt(nv * nv * (1.f - a2) + a2);
    const float gl = nv * std::sqrt(nl * nl * (1.f - a2) + a2);
    const float vis = 0.5f / std::max(gv + gl, 1e-8f);
    const float m = 1.f - vh, m2 = m * m;
    const float fw = m2 * m2 * m;
    const Eigen::Vector3f fresnel = s.f0 + (Eigen::Vector3f::Constant(s.f90) - s.f0) * fw;
    result += (d * vis) * fresnel;
  }
  return result * nl;
}

// Directional albedo of the specular lobe under uniform light (Karis' analytic fit of the
// split-sum table), for the environment term.
Eigen::Vector3f specular_albedo(const Surface& s) {
  if (s.f90 <= 0.f) return Eigen::Vector3f::Zero();
  const float nv = std::max(s.ns.dot(s.wo), 0.f);
  const float r = s.roughness;
  const float rx = -1.f * r + 1.f, ry = -0.0275f * r + 0.0425f;
  const float rz = -0.572f * r + 1.04f, rw = 0.022f * r - 0.04f;
  const float a004 = std::min(rx * rx, std::exp2(-9.28f * nv)) * rx + ry;
  const float scale = -1.04f * a004 + rz, bias = 1.04f * a004 + rw;
  return (s.f0 * scale + Eigen::Vector3f::Constant(s.f90 * bias)).cwiseMax(0.f);
}

}  // namespace rdpn::pbr
