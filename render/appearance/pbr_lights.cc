// Light evaluation (pbr_lights.h): the area lights' geometry, point and area light shading with
// shadow rays; and AreaLight::facing (pbr_renderer.h).
#include "render/appearance/pbr_lights.h"

#include <algorithm>
#include <cmath>

#include "render/appearance/pbr_brdf.h"
#include "render/appearance/pbr_rays.h"
#include "render/appearance/pbr_sampling.h"

namespace rdpn {

AreaLight AreaLight::facing(const Eigen::Vector3d& centre_cam_mm, const Eigen::Vector3d& normal,
                            double width_mm, double height_mm, const Eigen::Vector3f& radiance) {
  const Eigen::Vector3d n = normal.normalized();
  // Any edge perpendicular to n; the second one completes a frame with edge_u x edge_v = n.
  const Eigen::Vector3d helper =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d eu = n.cross(helper).normalized();
  const Eigen::Vector3d ev = n.cross(eu);
  AreaLight light;
  light.edge_u_mm = eu * width_mm;
  light.edge_v_mm = ev * height_mm;
  light.corner_cam_mm = centre_cam_mm - 0.5 * light.edge_u_mm - 0.5 * light.edge_v_mm;
  light.radiance = radiance;
  return light;
}

namespace pbr {
namespace {

constexpr float kPi = 3.14159265358979f;

// The angle between unit vectors a and b, accurate near 0 and pi.
float angle_between(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  if (a.dot(b) < 0.f) return kPi - 2.f * std::asin(std::min(1.f, 0.5f * (a + b).norm()));
  return 2.f * std::asin(std::min(1.f, 0.5f * (b - a).norm()));
}

}  // namespace

float clamped_cosine_integral(const AreaGeometry& light, const Eigen::Vector3f& org,
                              const Eigen::Vector3f& n) {
  // The light's corners relative to org, clipped to the half-space n . x >= 0 (Sutherland and
  // Hodgman): the clipped polygon stays convex and in the light's plane.
  const Eigen::Vector3f corners[4] = {light.corner - org, light.corner + light.edge_u - org,
                                      light.corner + light.edge_u + light.edge_v - org,
                                      light.corner + light.edge_v - org};
  Eigen::Vector3f clipped[5];
  int count = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3f& a = corners[i];
    const Eigen::Vector3f& b = corners[(i + 1) % 4];
    const float da = n.dot(a), db = n.dot(b);
    if (da >= 0.f) clipped[count++] = a;
    if ((da >= 0.f) != (db >= 0.f)) clipped[count++] = a + (da / (da - db)) * (b - a);
  }
  if (count < 3) return 0.f;
  // Lambert: the integral of w over the spherical polygon is 1/2 sum theta_i * u_i, u_i the unit
  // normal of the great circle through corners i and i + 1 (sign fixed below).
  Eigen::Vector3f unit[5];
  for (int i = 0; i < count; ++i) unit[i] = clipped[i].normalized();
  Eigen::Vector3f phi = Eigen::Vector3f::Zero();
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3f& a = unit[i];
    const Eigen::Vector3f& b = unit[(i + 1) % count];
    const Eigen::Vector3f c = a.cross(b);
    const float sin_theta = c.norm();
    if (!(sin_theta > 0.f)) continue;
    phi += (0.5f * angle_between(a, b) / sin_theta) * c;
  }
  // Every direction to the (convex) light has a positive component towards its plane.
  const float towards = light.normal.dot(org - light.corner) > 0.f ? -1.f : 1.f;
  if (phi.dot(light.normal) * towards < 0.f) phi = -phi;
  return std::max(0.f, n.dot(phi));
}

bool sample_rectangle_solid_angle(const AreaGeometry& light, const Eigen::Vector3f& org, float a,
                                  float b, Eigen::Vector3f& target, float& solid_angle) {
  // Ureña, Fajardo, King, "An Area-Preserving Parametrization for Spherical Rectangles" (2013),
  // in the rectangle's frame (x along edge_u, y along edge_v, z towards org's far side).
  const Eigen::Vector3f d = light.corner - org;
  float x0 = d.dot(light.unit_u), y0 = d.dot(light.unit_v), z0 = d.dot(light.normal);
  Eigen::Vector3f unit_z = light.normal;
  if (z0 > 0.f) {
    unit_z = -unit_z;
    z0 = -z0;
  }
  if (z0 > -1e-3f) return false;  // org (nearly) in the light's plane
  const float x1 = x0 + light.length_u, y1 = y0 + light.length_v;
  const Eigen::Vector3f v00(x0, y0, z0), v01(x0, y1, z0), v10(x1, y0, z0), v11(x1, y1, z0);
  const Eigen::Vector3f n0 = v00.cross(v10).normalized(), n1 = v10.cross(v11).normalized();
  const Eigen::Vector3f n2 = v11.cross(v01).normalized(), n3 = v01.cross(v00).normalized();
  const float g0 = angle_between(-n0, n1), g1 = angle_between(-n1, n2);
  const float g2 = angle_between(-n2, n3), g3 = angle_between(-n3, n0);
  solid_angle = g0 + g1 + g2 + g3 - 2.f * kPi;
  if (!(solid_angle > 1e-3f)) return false;  // too small for float: sample by area instead
  const float b0 = n0.z(), b1 = n2.z();
  const float au = a * (g0 + g1 - 2.f * kPi) + (a - 1.f) * (g2 + g3);
  const float fu = (std::cos(au) * b0 - b1) / std::sin(au);
  float cu = std::copysign(1.f / std::sqrt(fu * fu + b0 * b0), fu);
  cu = std::clamp(cu, -0.99999994f, 0.99999994f);
  const float xu = std::clamp(-(cu * z0) / std::sqrt(std::max(0.f, 1.f - cu * cu)), x0, x1);
  const float dd = std::sqrt(xu * xu + z0 * z0);
  const float h0 = y0 / std::sqrt(dd * dd + y0 * y0), h1 = y1 / std::sqrt(dd * dd + y1 * y1);
  const float hv = h0 + b * (h1 - h0), hv2 = hv * hv;
  const float yv = hv2 < 1.f - 1e-6f ? hv * dd / std::sqrt(1.f - hv2) : y1;
  target = org + xu * light.unit_u + yv * light.unit_v + z0 * unit_z;
  return std::isfinite(target.x()) && std::isfinite(target.y()) && std::isfinite(target.z());
}

std::vector<AreaGeometry> area_geometries(const Lighting& lighting) {
  std::vector<AreaGeometry> areas;
  for (const AreaLight& light : lighting.area_lights) {
    AreaGeometry g;
    g.corner = light.corner_cam_mm.cast<float>();
    g.edge_u = light.edge_u_mm.cast<float>();
    g.edge_v = light.edge_v_mm.cast<float>();
    const Eigen::Vector3f cross = g.edge_u.cross(g.edge_v);
    g.area = cross.norm();
    if (!(g.area > 0.f)) continue;
    g.normal = cross / g.area;
    g.length_u = g.edge_u.norm();
    g.length_v = g.edge_v.norm();
    g.unit_u = g.edge_u / g.length_u;
    g.unit_v = g.edge_v / g.length_v;
    g.rectangle = std::abs(g.unit_u.dot(g.unit_v)) < 1e-5f;
    g.radiance = light.radiance;
    g.two_sided = light.two_sided;
    areas.push_back(g);
  }
  return areas;
}

void add_direct16(const FrameContext& frame, const Surface* surfaces, const bool* active,
                  const Eigen::Vector3f* weight, const uint64_t* keys, const uint32_t* perm_seeds,
                  int sample, uint64_t area_purpose, Eigen::Vector3f* out) {
  const PbrOptions& options = *frame.options;
  RayPacket16 rays;
  Eigen::Vector3f contribution[16];
  uint8_t occluded[16];
  // Each lane's shadow ray origin, off its surface along the geometric normal.
  Eigen::Vector3f origin[16];
  for (int lane = 0; lane < 16; ++lane) {
    if (active[lane])
      origin[lane] = surfaces[lane].p + surfaces[lane].ng * ray_offset(surfaces[lane].p);
  }
  auto flush = [&]() {
    bool any = false;
    for (int lane = 0; lane < 16; ++lane) any = any || rays.valid[lane];
    if (!any) return;
    if (options.shadows) {
      frame.scene->occluded16(rays, occluded);
    } else {
      std::fill(occluded, occluded + 16, uint8_t{0});
    }
    for (int lane = 0; lane < 16; ++lane) {
      if (rays.valid[lane] && !occluded[lane]) out[lane] += contribution[lane];
    }
  };
  for (const PointLight& light : frame.lighting->point_lights) {
    const Eigen::Vector3f position = light.position_cam_mm.cast<float>();
    for (int lane = 0; lane < 16; ++lane) {
      rays.valid[lane] = 0;
      if (!active[lane]) continue;
      const Surface& s = surfaces[lane];
      const Eigen::Vector3f& org = origin[lane];
      const Eigen::Vector3f to_light = position - org;
      const float d2 = to_light.squaredNorm();
      if (!(d2 > 0.f)) continue;
      const Eigen::Vector3f wi = to_light / std::sqrt(d2);
      const Eigen::Vector3f f = brdf_cos(s, wi);
      if (f.isZero()) continue;
      // Irradiance I / d_m^2 with d in metres.
      const float irradiance = light.intensity * 1e6f / d2;
      contribution[lane] = f.cwiseProduct(light.color) * irradiance;
      contribution[lane] = contribution[lane].cwiseProduct(weight[lane]);
      set_lane(rays, lane, org, to_light, 1.f - 1e-4f);
    }
    flush();
  }
  const int k_count = std::max(1, options.area_light_samples);
  const Strata strata(std::max(1, options.samples_per_pixel) * k_count);
  constexpr float kInvPi = 1.f / 3.14159265358979f;
  for (size_t light_index = 0; light_index < frame.areas.size(); ++light_index) {
    const AreaGeometry& light = frame.areas[light_index];
    const uint64_t purpose = area_purpose + 0x100 * light_index;
    const auto perm_offset = static_cast<uint32_t>(light_index * 0x9E3779B9u);
    // Where the Lambert term is exact: each lane's unshadowed diffuse radiance, and the
    // diffuse BRDF * radiance that the samples' control variate subtracts again.
    Eigen::Vector3f lambert[16];
    bool lit_side[16];
    for (int lane = 0; lane < 16; ++lane) {
      if (!active[lane]) continue;
      const Surface& s = surfaces[lane];
      const Eigen::Vector3f& org = origin[lane];
      lit_side[lane] = light.two_sided || light.normal.dot(org - light.corner) > 0.f;
      lambert[lane] = s.diffuse.cwiseProduct(light.radiance).cwiseProduct(weight[lane]) * kInvPi;
      if (options.analytic_diffuse && lit_side[lane]) {
        out[lane] += lambert[lane] * clamped_cosine_integral(light, org, s.ns);
      }
    }
    float solid_angle[16];  // of the light at each lane (0: sampled by area)
    for (int k = 0; k < k_count; ++k) {
      const auto stratum = static_cast<uint32_t>(sample * k_count + k);
      for (int lane = 0; lane < 16; ++lane) {
        rays.valid[lane] = 0;
        solid_angle[lane] = 0.f;
        if (!active[lane] || !lit_side[lane]) continue;
        const Surface& s = surfaces[lane];
        float a, b;
        sample_2d(options.progressive_samples, strata, stratum, perm_seeds[lane] ^ perm_offset,
                  hash3(keys[lane], stratum, purpose), a, b);
        const Eigen::Vector3f& org = origin[lane];
        // Uniform in solid angle where asked and the light is a rectangle (the estimate's
        // weight is the solid angle), else uniform by area (cos_light * area / d^2).
        Eigen::Vector3f target;
        const bool by_angle =
            options.solid_angle_sampling && light.rectangle &&
            sample_rectangle_solid_angle(light, org, a, b, target, solid_angle[lane]);
        if (!by_angle) {
          solid_angle[lane] = 0.f;
          target = light.corner + a * light.edge_u + b * light.edge_v;
        }
        const Eigen::Vector3f to_light = target - org;
        const float d2 = to_light.squaredNorm();
        if (!(d2 > 0.f)) continue;
        const Eigen::Vector3f wi = to_light / std::sqrt(d2);
        const float cos_light = std::abs(light.normal.dot(wi));
        if (!(cos_light > 0.f)) continue;
        // 1 / the density of wi per steradian.
        const float inv_pdf = by_angle ? solid_angle[lane] : cos_light * light.area / d2;
        const float geometry = inv_pdf / static_cast<float>(k_count);
        if (options.analytic_diffuse) {
          // The control variate: the unshadowed Lambert term's sample, taken out whether or not
          // the shadow ray reaches the light (its exact integral was added above).
          out[lane] -= lambert[lane] * (std::max(0.f, s.ns.dot(wi)) * geometry);
        }
        const BrdfCos f = brdf_cos_parts(s, wi);
        if (f.zero()) continue;
        float specular_weight = 1.f;
        if (options.specular_mis && has_glossy_lobe(s)) {
          const float light_pdf = 1.f / inv_pdf, lobe_pdf = ggx_reflection_pdf(s, wi);
          specular_weight = light_pdf * light_pdf / (light_pdf * light_pdf + lobe_pdf * lobe_pdf);
        }
        contribution[lane] = (f.diffuse + specular_weight * f.specular)
                                 .cwiseProduct(light.radiance)
                                 .cwiseProduct(weight[lane]) *
                             geometry;
        set_lane(rays, lane, org, to_light, 1.f - 1e-4f);
      }
      flush();
      if (!options.specular_mis) continue;
      // The lobe's samples: a reflection drawn from GGX, kept where it meets the light.
      for (int lane = 0; lane < 16; ++lane) {
        rays.valid[lane] = 0;
        if (!active[lane] || !lit_side[lane] || !has_glossy_lobe(surfaces[lane])) continue;
        const Surface& s = surfaces[lane];
        float u1, u2;
        sample_2d(options.progressive_samples, strata, stratum,
                  perm_seeds[lane] ^ perm_offset ^ 0x5bd1e995u,
                  hash3(keys[lane], stratum, purpose + (uint64_t{kLobeSample} << 32)), u1, u2);
        const Eigen::Vector3f wi = sample_ggx_reflection(s, u1, u2);
        const Eigen::Vector3f& org = origin[lane];
        const float facing = light.normal.dot(wi);
        if (facing == 0.f) continue;
        const float t = light.normal.dot(light.corner - org) / facing;
        if (!(t > 0.f)) continue;
        const Eigen::Vector3f rel = org + t * wi - light.corner;
        const float cu = rel.dot(light.edge_u) / (light.length_u * light.length_u);
        const float cv = rel.dot(light.edge_v) / (light.length_v * light.length_v);
        if (!(cu >= 0.f && cu <= 1.f && cv >= 0.f && cv <= 1.f)) continue;
        const BrdfCos f = brdf_cos_parts(s, wi);
        if (f.specular.isZero()) continue;
        const float lobe_pdf = ggx_reflection_pdf(s, wi);
        if (!(lobe_pdf > 0.f)) continue;
        const float light_pdf = solid_angle[lane] > 0.f ? 1.f / solid_angle[lane]
                                                        : t * t / (std::abs(facing) * light.area);
        const float lobe_weight =
            lobe_pdf * lobe_pdf / (light_pdf * light_pdf + lobe_pdf * lobe_pdf);
        contribution[lane] = f.specular.cwiseProduct(light.radiance).cwiseProduct(weight[lane]) *
                             (lobe_weight / (lobe_pdf * static_cast<float>(k_count)));
        set_lane(rays, lane, org, t * wi, 1.f - 1e-4f);
      }
      flush();
    }
  }
}

}  // namespace pbr
}  // namespace rdpn
