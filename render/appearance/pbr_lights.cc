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
      const Eigen::Vector3f org = s.p + s.ng * ray_offset(s.p);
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
  for (size_t light_index = 0; light_index < frame.areas.size(); ++light_index) {
    const AreaGeometry& light = frame.areas[light_index];
    const uint64_t purpose = area_purpose + 0x100 * light_index;
    const auto perm_offset = static_cast<uint32_t>(light_index * 0x9E3779B9u);
    for (int k = 0; k < k_count; ++k) {
      const auto stratum = static_cast<uint32_t>(sample * k_count + k);
      for (int lane = 0; lane < 16; ++lane) {
        rays.valid[lane] = 0;
        if (!active[lane]) continue;
        const Surface& s = surfaces[lane];
        float a, b;
        stratified(strata, stratum, perm_seeds[lane] ^ perm_offset,
                   hash3(keys[lane], stratum, purpose), a, b);
        const Eigen::Vector3f target = light.corner + a * light.edge_u + b * light.edge_v;
        const Eigen::Vector3f org = s.p + s.ng * ray_offset(s.p);
        const Eigen::Vector3f to_light = target - org;
        const float d2 = to_light.squaredNorm();
        if (!(d2 > 0.f)) continue;
        const Eigen::Vector3f wi = to_light / std::sqrt(d2);
        float cos_light = -light.normal.dot(wi);
        if (light.two_sided) cos_light = std::abs(cos_light);
        if (cos_light <= 0.f) continue;
        const Eigen::Vector3f f = brdf_cos(s, wi);
        if (f.isZero()) continue;
        const float geometry = cos_light * light.area / d2 / static_cast<float>(k_count);
        contribution[lane] = f.cwiseProduct(light.radiance).cwiseProduct(weight[lane]) * geometry;
        set_lane(rays, lane, org, to_light, 1.f - 1e-4f);
      }
      flush();
    }
  }
}

}  // namespace pbr
}  // namespace rdpn
