// The BRDF (pbr_brdf.h): GGX specular plus Lambert diffuse, and the specular lobe's directional
// albedo for the environment term.
#include "render/appearance/pbr_brdf.h"

#include <algorithm>
#include <cmath>

namespace rdpn::pbr {
namespace {

constexpr float kPi = 3.14159265358979f;

}  // namespace

BrdfCos brdf_cos_parts(const Surface& s, const Eigen::Vector3f& wi) {
  BrdfCos out;
  const float nl = s.ns.dot(wi);
  if (nl <= 0.f || s.ng.dot(wi) <= 0.f) return out;
  const float nv = std::max(s.ns.dot(s.wo), 1e-4f);
  out.diffuse = s.diffuse * (nl / kPi);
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
    out.specular = (d * vis * nl) * fresnel;
  }
  return out;
}

Eigen::Vector3f brdf_cos(const Surface& s, const Eigen::Vector3f& wi) {
  const BrdfCos parts = brdf_cos_parts(s, wi);
  return parts.diffuse + parts.specular;
}

namespace {

// An orthonormal basis (t, b, n) around unit n (Duff et al. 2017).
void basis_around(const Eigen::Vector3f& n, Eigen::Vector3f& t, Eigen::Vector3f& b) {
  const float sign = std::copysign(1.f, n.z());
  const float a = -1.f / (sign + n.z());
  const float bxy = n.x() * n.y() * a;
  t = Eigen::Vector3f(1.f + sign * n.x() * n.x() * a, sign * bxy, -sign * n.x());
  b = Eigen::Vector3f(bxy, sign + n.y() * n.y() * a, -n.y());
}

}  // namespace

Eigen::Vector3f sample_ggx_reflection(const Surface& s, float u1, float u2) {
  Eigen::Vector3f t, b;
  basis_around(s.ns, t, b);
  const Eigen::Vector3f v =
      Eigen::Vector3f(s.wo.dot(t), s.wo.dot(b), std::max(s.wo.dot(s.ns), 1e-4f)).normalized();
  const float alpha = s.alpha;
  // Heitz 2018: the visible normals of the stretched (alpha = 1) configuration.
  const Eigen::Vector3f vh = Eigen::Vector3f(alpha * v.x(), alpha * v.y(), v.z()).normalized();
  const float lensq = vh.x() * vh.x() + vh.y() * vh.y();
  const Eigen::Vector3f t1 =
      lensq > 0.f ? Eigen::Vector3f(Eigen::Vector3f(-vh.y(), vh.x(), 0.f) / std::sqrt(lensq))
                  : Eigen::Vector3f(Eigen::Vector3f::UnitX());
  const Eigen::Vector3f t2 = vh.cross(t1);
  const float r = std::sqrt(u1), phi = 2.f * kPi * u2;
  const float p1 = r * std::cos(phi);
  float p2 = r * std::sin(phi);
  const float blend = 0.5f * (1.f + vh.z());
  p2 = (1.f - blend) * std::sqrt(std::max(0.f, 1.f - p1 * p1)) + blend * p2;
  const Eigen::Vector3f nh =
      p1 * t1 + p2 * t2 + std::sqrt(std::max(0.f, 1.f - p1 * p1 - p2 * p2)) * vh;
  const Eigen::Vector3f m =
      Eigen::Vector3f(alpha * nh.x(), alpha * nh.y(), std::max(0.f, nh.z())).normalized();
  const Eigen::Vector3f h = (m.x() * t + m.y() * b + m.z() * s.ns).normalized();
  return (2.f * s.wo.dot(h) * h - s.wo).normalized();
}

float ggx_reflection_pdf(const Surface& s, const Eigen::Vector3f& wi) {
  const float nv = std::max(s.ns.dot(s.wo), 1e-4f);
  const Eigen::Vector3f h = (wi + s.wo).normalized();
  const float nh = s.ns.dot(h);
  if (nh <= 0.f || s.wo.dot(h) <= 0.f) return 0.f;
  const float a2 = s.alpha * s.alpha;
  const float d_denom = nh * nh * (a2 - 1.f) + 1.f;
  const float d = a2 / (kPi * d_denom * d_denom);
  const float g1 = 2.f * nv / (nv + std::sqrt(a2 + (1.f - a2) * nv * nv));
  return g1 * d / (4.f * nv);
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
