#include "render/appearance/pbr_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "render/util/error.h"
#include "render/util/random.h"

namespace rdpn {
namespace {

constexpr float kPi = 3.14159265358979f;

// ---------------------------------------------------------------------------------------------
// Per-pixel random numbers: every value is a hash of (frame seed, pixel, sample, purpose), so a
// pixel's samples do not depend on which thread renders it or in which order.

enum Purpose : uint64_t {
  kPixelJitter = 1,
  kAreaLight = 2,
  kBounce = 3,
  kBounceAreaLight = 4,
  kPermutation = 16,  // + purpose: the stratum permutation of that purpose
};

inline uint64_t hash3(uint64_t key, uint64_t sample, uint64_t purpose) {
  return mix64(key ^ mix64(sample * 0x9E3779B97F4A7C15ull + purpose * 0xD1B54A32D192ED03ull));
}

// Two uniforms in [0, 1) from the 64 bits of one hash.
inline void two_uniforms(uint64_t h, float& a, float& b) {
  a = static_cast<float>(h >> 40) * 0x1.0p-24f;
  b = static_cast<float>((h >> 8) & 0xFFFFFFu) * 0x1.0p-24f;
}

// Kensler's hashed permutation of [0, l) (Correlated Multi-Jittered Sampling, 2013).
uint32_t permute(uint32_t i, uint32_t l, uint32_t p) {
  if (l <= 1) return 0;
  uint32_t w = l - 1;
  w |= w >> 1;
  w |= w >> 2;
  w |= w >> 4;
  w |= w >> 8;
  w |= w >> 16;
  do {
    i ^= p;
    i *= 0xe170893d;
    i ^= p >> 16;
    i ^= (i & w) >> 4;
    i ^= p >> 8;
    i *= 0x0929eb3f;
    i ^= p >> 23;
    i ^= (i & w) >> 1;
    i *= 1 | p >> 27;
    i *= 0x6935fa69;
    i ^= (i & w) >> 11;
    i *= 0x74dcb303;
    i ^= (i & w) >> 2;
    i *= 0x9e501cc3;
    i ^= (i & w) >> 2;
    i *= 0xc860a3df;
    i &= w;
    i ^= i >> 5;
  } while (i >= l);
  return (i + p) % l;
}

// Strata of a near-square grid holding `count` cells (some left over when count is not a square).
struct Strata {
  uint32_t count = 1, grid = 1;
  explicit Strata(int n) : count(static_cast<uint32_t>(std::max(n, 1))) {
    grid = static_cast<uint32_t>(std::ceil(std::sqrt(static_cast<double>(count))));
  }
};

// Stratified 2-D point of stratum `index` (cells visited in the order of a hashed permutation
// seeded by `perm_seed`, jittered inside the cell by the two uniforms of `jitter_hash`).
inline void stratified(const Strata& strata, uint32_t index, uint32_t perm_seed,
                       uint64_t jitter_hash, float& x, float& y) {
  const uint32_t cell = permute(index, strata.grid * strata.grid, perm_seed);
  float jx, jy;
  two_uniforms(jitter_hash, jx, jy);
  const float inv = 1.f / static_cast<float>(strata.grid);
  x = (static_cast<float>(cell % strata.grid) + jx) * inv;
  y = (static_cast<float>(cell / strata.grid) + jy) * inv;
}

// ---------------------------------------------------------------------------------------------
// Surfaces and the BRDF.

struct SceneItem {
  const TriangleMesh* mesh = nullptr;
  Eigen::Matrix3f normal_to_cam;  // R * diag(1 / scale): object normals to the camera frame
  Eigen::Vector3f scale;
  Material material;
  const std::vector<Eigen::Vector3f>* linear_colors = nullptr;  // kMesh, no texture
  const TextureImage* texture = nullptr;                        // kMesh with UVs
};

struct Surface {
  Eigen::Vector3f p;   // camera frame, mm
  Eigen::Vector3f ng;  // geometric normal, unit, facing wo
  Eigen::Vector3f ns;  // shading normal, unit, same side as ng
  Eigen::Vector3f wo;  // towards the viewer, unit
  Eigen::Vector3f diffuse;
  Eigen::Vector3f f0;
  float f90 = 1;
  float alpha = 0.25f;
  float roughness = 0.5f;
  Eigen::Vector3f emission;
};

// The surface seen by a hit of the ray org + t dir. `secondary` (bounce hits, whose colour is
// blurred by the diffuse bounce anyway) uses a procedural texture's mean colour, not the pattern.
Surface surface_at(const SceneItem& item, const RayHit& hit, const Eigen::Vector3f& org,
                   const Eigen::Vector3f& dir, bool secondary) {
  const TriangleMesh& mesh = *item.mesh;
  const auto& face = mesh.faces[hit.triangle];
  const float w = 1.f - hit.bary_u - hit.bary_v, bu = hit.bary_u, bv = hit.bary_v;
  const Eigen::Vector3f& a = mesh.vertices_mm[face[0]];
  const Eigen::Vector3f& b = mesh.vertices_mm[face[1]];
  const Eigen::Vector3f& c = mesh.vertices_mm[face[2]];
  const Eigen::Vector3f ng_obj = (b - a).cross(c - a);
  Surface s;
  s.p = org + hit.depth_mm * dir;
  s.wo = -dir.normalized();
  s.ng = (item.normal_to_cam * ng_obj).normalized();
  if (mesh.has_normals()) {
    const Eigen::Vector3f n_obj =
        w * mesh.normals[face[0]] + bu * mesh.normals[face[1]] + bv * mesh.normals[face[2]];
    s.ns = (item.normal_to_cam * n_obj).normalized();
    if (!s.ns.allFinite()) s.ns = s.ng;
  } else {
    s.ns = s.ng;
  }
  if (!s.ng.allFinite()) s.ng = s.wo;  // degenerate triangle
  // Two-sided shading: the normals face the viewer.
  if (s.ng.dot(s.wo) < 0) s.ng = -s.ng;
  if (s.ns.dot(s.ng) < 0) s.ns = -s.ns;
  if (s.ns.dot(s.wo) < 1e-3f) s.ns = s.ng;

  const Material& m = item.material;
  Eigen::Vector3f base = m.base_color;
  switch (m.albedo) {
    case AlbedoSource::kMesh:
      if (item.texture) {
        const Eigen::Vector2f uv =
            w * mesh.uvs[face[0]] + bu * mesh.uvs[face[1]] + bv * mesh.uvs[face[2]];
        base = item.texture->sample(uv.x(), uv.y());
      } else if (item.linear_colors) {
        const auto& colors = *item.linear_colors;
        base = w * colors[face[0]] + bu * colors[face[1]] + bv * colors[face[2]];
      }
      base = base.cwiseProduct(m.tint);
      break;
    case AlbedoSource::kConstant:
      break;
    case AlbedoSource::kProcedural: {
      if (secondary) {
        base = 0.5f * (m.procedural.color_a + m.procedural.color_b);
        break;
      }
      const Eigen::Vector3f x_obj = w * a + bu * b + bv * c;
      base =
          evaluate(m.procedural, x_obj.cwiseProduct(item.scale), ng_obj.cwiseQuotient(item.scale));
      break;
    }
    case AlbedoSource::kImage: {
      const Eigen::Vector3f x = (w * a + bu * b + bv * c).cwiseProduct(item.scale);
      const Eigen::Vector3f n = ng_obj.cwiseQuotient(item.scale).cwiseAbs();
      int drop = 2;
      if (n.x() >= n.y() && n.x() >= n.z()) {
        drop = 0;
      } else if (n.y() >= n.z()) {
        drop = 1;
      }
      const float scale = m.image_scale_mm > 0 ? m.image_scale_mm : 1.f;
      if (m.image) base = m.image->sample(x((drop + 1) % 3) / scale, x((drop + 2) % 3) / scale);
      break;
    }
  }
  base = base.cwiseMax(0.f).cwiseMin(1.f);
  const float metallic = std::clamp(m.metallic, 0.f, 1.f);
  const float f0_dielectric = 0.08f * std::clamp(m.specular, 0.f, 1.f);
  s.diffuse = (1.f - metallic) * base;
  s.f0 = Eigen::Vector3f::Constant(f0_dielectric * (1.f - metallic)) + metallic * base;
  // Filament's F90: a surface without specular (F0 = 0) has no Fresnel reflection at all.
  s.f90 = std::clamp(50.f * s.f0.maxCoeff(), 0.f, 1.f);
  s.roughness = std::clamp(m.roughness, 0.045f, 1.f);
  s.alpha = s.roughness * s.roughness;
  s.emission = m.emission;
  return s;
}

// BRDF times cos(n, wi) for unit wi; zero below the geometric or shading horizon.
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

inline float ray_offset(const Eigen::Vector3f& p) {
  return 5e-5f * p.cwiseAbs().sum() + 0.01f;
}

inline void set_lane(RayPacket16& rays, int lane, const Eigen::Vector3f& org,
                     const Eigen::Vector3f& dir, float tfar) {
  rays.valid[lane] = -1;
  rays.org_x[lane] = org.x();
  rays.org_y[lane] = org.y();
  rays.org_z[lane] = org.z();
  rays.dir_x[lane] = dir.x();
  rays.dir_y[lane] = dir.y();
  rays.dir_z[lane] = dir.z();
  rays.tnear[lane] = 0.f;
  rays.tfar[lane] = tfar;
}

struct AreaGeometry {
  Eigen::Vector3f corner, edge_u, edge_v, normal;  // normal unit
  float area = 0;
  Eigen::Vector3f radiance;
  bool two_sided = false;
};

struct FrameContext {
  const FrameScene* scene = nullptr;
  const std::vector<SceneItem>* items = nullptr;
  const Lighting* lighting = nullptr;
  std::vector<AreaGeometry> areas;
  const PbrOptions* options = nullptr;
};

// Direct light (point and area lights, with shadow rays) reflected towards wo by the surfaces of
// the lanes in `active`, times weight[lane], added to out[lane]. `keys`, `perm_seeds`, `sample`
// and `area_purpose` select the area light samples; area strata are (sample, k) of
// samples_per_pixel * area_light_samples.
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

// Cosine-weighted direction around unit n from (x, y) in [0, 1)^2.
Eigen::Vector3f cosine_direction(const Eigen::Vector3f& n, float x, float y) {
  const float r = std::sqrt(x), phi = 2.f * kPi * y;
  const float lx = r * std::cos(phi), ly = r * std::sin(phi);
  const float lz = std::sqrt(std::max(0.f, 1.f - x));
  // Orthonormal basis (Duff et al. 2017).
  const float sign = std::copysign(1.f, n.z());
  const float a = -1.f / (sign + n.z());
  const float bxy = n.x() * n.y() * a;
  const Eigen::Vector3f t(1.f + sign * n.x() * n.x() * a, sign * bxy, -sign * n.x());
  const Eigen::Vector3f bt(bxy, sign + n.y() * n.y() * a, -n.y());
  return (lx * t + ly * bt + lz * n).normalized();
}

inline float tone(float x, ToneMap tone_map) {
  switch (tone_map) {
    case ToneMap::kClamp:
      return x;
    case ToneMap::kReinhard:
      return x / (1.f + x);
    case ToneMap::kAces:
      return (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  }
  return x;
}

// Display luma (what the adaptive sampler measures noise in): exposure, tone map, sRGB curve.
inline float display_luma(const Eigen::Vector3f& rgb, const PbrOptions& options) {
  const float y = options.exposure * (0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z());
  return linear_to_srgb(std::min(tone(std::max(y, 0.f), options.tone_map), 1.f));
}

// Renders the 4 x 4 block at (u0, v0) into `radiance` (RGB floats, row-major, image size).
void render_block(const FrameContext& frame, const Intrinsics& camera, int u0, int v0,
                  uint64_t frame_seed, const std::vector<RayHit>* primary_hits, float* radiance) {
  const PbrOptions& options = *frame.options;
  const Lighting& lighting = *frame.lighting;
  const std::vector<SceneItem>& items = *frame.items;
  const int spp = std::max(1, options.samples_per_pixel);
  const bool adaptive = options.adaptive_threshold > 0.f && spp > 2;
  const int min_samples = std::min(std::max(options.adaptive_min_samples, 2), spp);
  const Eigen::Vector3f background =
      lighting.background.minCoeff() >= 0.f ? lighting.background : lighting.environment;
  const Strata jitter_strata(spp - 1), bounce_strata(spp);

  bool in_image[16], done[16];
  uint64_t keys[16];
  uint32_t jitter_perm[16], area_perm[16], bounce_perm[16], bounce_area_perm[16];
  size_t pixel_of[16];
  Eigen::Vector3f sum[16];
  float luma_sum[16], luma_sq[16];
  int taken[16];
  for (int lane = 0; lane < 16; ++lane) {
    const int u = u0 + (lane & 3), v = v0 + (lane >> 2);
    in_image[lane] = u < camera.width && v < camera.height;
    done[lane] = !in_image[lane];
    pixel_of[lane] = in_image[lane] ? static_cast<size_t>(v) * camera.width + u : 0;
    keys[lane] = mix64(frame_seed ^ mix64(pixel_of[lane] + 0x51ED2701ull));
    jitter_perm[lane] = static_cast<uint32_t>(hash3(keys[lane], 0, kPermutation + kPixelJitter));
    area_perm[lane] = static_cast<uint32_t>(hash3(keys[lane], 0, kPermutation + kAreaLight));
    bounce_perm[lane] = static_cast<uint32_t>(hash3(keys[lane], 0, kPermutation + kBounce));
    bounce_area_perm[lane] =
        static_cast<uint32_t>(hash3(keys[lane], 0, kPermutation + kBounceAreaLight));
    sum[lane].setZero();
    luma_sum[lane] = luma_sq[lane] = 0.f;
    taken[lane] = 0;
  }
  const Eigen::Vector3f ones = Eigen::Vector3f::Ones();
  Eigen::Vector3f unit_weight[16];
  for (auto& wgt : unit_weight) wgt = ones;

  RayPacket16 rays;
  RayHit hits[16];
  Surface surfaces[16];
  bool active[16];
  Eigen::Vector3f dirs[16];
  Eigen::Vector3f out[16];
  Surface bounce_surfaces[16];
  bool bounce_active[16];
  Eigen::Vector3f bounce_weight[16];
  for (int sample = 0; sample < spp; ++sample) {
    if (std::all_of(done, done + 16, [](bool d) { return d; })) break;
    const bool reuse = sample == 0 && primary_hits;
    // Camera rays: the pixel centre for sample 0, stratified jitter for the others.
    for (int lane = 0; lane < 16; ++lane) {
      rays.valid[lane] = 0;
      hits[lane] = RayHit{};
      if (done[lane]) continue;
      const int u = u0 + (lane & 3), v = v0 + (lane >> 2);
      float dx = 0, dy = 0;
      if (sample > 0) {
        float x, y;
        stratified(jitter_strata, static_cast<uint32_t>(sample - 1), jitter_perm[lane],
                   hash3(keys[lane], static_cast<uint64_t>(sample), kPixelJitter), x, y);
        dx = x - 0.5f;
        dy = y - 0.5f;
      }
      dirs[lane] = Eigen::Vector3f(static_cast<float>((u + dx - camera.cx) / camera.fx),
                                   static_cast<float>((v + dy - camera.cy) / camera.fy), 1.f);
      if (reuse) {
        hits[lane] = (*primary_hits)[pixel_of[lane]];
      } else {
        set_lane(rays, lane, Eigen::Vector3f::Zero(), dirs[lane],
                 std::numeric_limits<float>::infinity());
      }
    }
    if (!reuse) frame.scene->intersect16(rays, hits, true);

    for (int lane = 0; lane < 16; ++lane) {
      active[lane] = false;
      out[lane].setZero();
      if (done[lane]) continue;
      if (!hits[lane].hit()) {
        out[lane] = background;
        continue;
      }
      const Surface& s = surfaces[lane] = surface_at(items[hits[lane].instance], hits[lane],
                                                     Eigen::Vector3f::Zero(), dirs[lane], false);
      active[lane] = true;
      out[lane] = s.emission + specular_albedo(s).cwiseProduct(lighting.environment);
      if (!options.indirect_bounce) out[lane] += s.diffuse.cwiseProduct(lighting.environment);
    }
    add_direct16(frame, surfaces, active, unit_weight, keys, area_perm, sample, kAreaLight, out);

    if (options.indirect_bounce) {
      // One diffuse bounce: cosine-weighted, so the estimate is diffuse albedo * incoming.
      for (int lane = 0; lane < 16; ++lane) {
        rays.valid[lane] = 0;
        if (!active[lane]) continue;
        const Surface& s = surfaces[lane];
        float x, y;
        stratified(bounce_strata, static_cast<uint32_t>(sample), bounce_perm[lane],
                   hash3(keys[lane], static_cast<uint64_t>(sample), kBounce), x, y);
        const Eigen::Vector3f dir = cosine_direction(s.ns, x, y);
        if (dir.dot(s.ng) <= 0.f) continue;
        dirs[lane] = dir;
        set_lane(rays, lane, s.p + s.ng * ray_offset(s.p), dir,
                 std::numeric_limits<float>::infinity());
      }
      frame.scene->intersect16(rays, hits);
      for (int lane = 0; lane < 16; ++lane) {
        bounce_active[lane] = false;
        if (!rays.valid[lane]) continue;
        const Eigen::Vector3f& albedo = surfaces[lane].diffuse;
        if (!hits[lane].hit()) {
          out[lane] += albedo.cwiseProduct(lighting.environment);
          continue;
        }
        const Eigen::Vector3f org(rays.org_x[lane], rays.org_y[lane], rays.org_z[lane]);
        const Surface& b = bounce_surfaces[lane] =
            surface_at(items[hits[lane].instance], hits[lane], org, dirs[lane], true);
        bounce_active[lane] = true;
        bounce_weight[lane] = albedo;
        out[lane] += albedo.cwiseProduct(
            b.emission + (b.diffuse + specular_albedo(b)).cwiseProduct(lighting.environment));
      }
      add_direct16(frame, bounce_surfaces, bounce_active, bounce_weight, keys, bounce_area_perm,
                   sample, kBounceAreaLight, out);
    }
    for (int lane = 0; lane < 16; ++lane) {
      if (done[lane]) continue;
      sum[lane] += out[lane];
      ++taken[lane];
      if (!adaptive) continue;
      const float y = display_luma(out[lane], options);
      luma_sum[lane] += y;
      luma_sq[lane] += y * y;
      // Stop once the standard error of the mean display luma is below the threshold (checked
      // after min_samples and then every 4 samples).
      const int n = taken[lane];
      if (n >= min_samples && (n - min_samples) % 4 == 0) {
        const float mean = luma_sum[lane] / static_cast<float>(n);
        const float variance = std::max(0.f, luma_sq[lane] / static_cast<float>(n) - mean * mean);
        const float std_error = std::sqrt(variance / static_cast<float>(n - 1));
        if (std_error <= options.adaptive_threshold) done[lane] = true;
      }
    }
  }
  for (int lane = 0; lane < 16; ++lane) {
    if (!in_image[lane]) continue;
    float* px = radiance + 3 * pixel_of[lane];
    const float inv = 1.f / static_cast<float>(std::max(taken[lane], 1));
    for (int c = 0; c < 3; ++c) px[c] = sum[lane](c) * inv;
  }
}

}  // namespace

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

struct PbrRenderer::Impl {
  std::mutex mutex;
  TextureCache files;
  // Keyed by obj_id (>= 0) or -(extra handle + 1).
  std::map<int64_t, std::shared_ptr<const TextureImage>> textures;
  std::map<int64_t, std::shared_ptr<const std::vector<Eigen::Vector3f>>> colors;
};

PbrRenderer::PbrRenderer(const LabelRenderer& labels)
    : labels_(labels), impl_(std::make_unique<Impl>()) {}
PbrRenderer::~PbrRenderer() = default;
PbrRenderer::PbrRenderer(PbrRenderer&&) noexcept = default;

cv::Mat PbrRenderer::render_linear(const Intrinsics& camera,
                                   const std::vector<GtInstance>& instances,
                                   const std::vector<ExtraInstance>& extras,
                                   const std::vector<Material>& materials, const Lighting& lighting,
                                   const PbrOptions& options, uint64_t frame_seed,
                                   const std::vector<RayHit>* primary_hits) const {
  RDPN_CHECK(camera.width > 0 && camera.height > 0) << "camera size";
  RDPN_CHECK(!primary_hits ||
             primary_hits->size() == static_cast<size_t>(camera.width) * camera.height)
      << "primary hits of another image size";
  const std::vector<MeshInstance> placed = labels_.mesh_instances(instances, extras);
  std::vector<SceneItem> items(placed.size());
  for (size_t i = 0; i < placed.size(); ++i) {
    SceneItem& item = items[i];
    const int index = static_cast<int>(i);
    item.mesh = &labels_.mesh_at(index, instances, extras);
    item.scale = placed[i].scale.cast<float>();
    item.normal_to_cam =
        (placed[i].cam_from_obj.R * placed[i].scale.cwiseInverse().asDiagonal()).cast<float>();
    item.material = i < materials.size() ? materials[i] : Material{};
    if (item.material.albedo != AlbedoSource::kMesh) continue;
    const int64_t key = i < instances.size()
                            ? static_cast<int64_t>(instances[i].obj_id)
                            : -static_cast<int64_t>(extras[i - instances.size()].mesh) - 1;
    const TriangleMesh& mesh = *item.mesh;
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (mesh.has_texture() && mesh.has_uvs()) {
      auto& texture = impl_->textures[key];
      if (!texture) {
        texture = mesh.texture.empty()
                      ? TextureImage::decode(mesh.embedded_texture,
                                             "mesh of scene index " + std::to_string(index))
                      : impl_->files.get(mesh.texture);
      }
      item.texture = texture.get();
    } else if (mesh.has_colors()) {
      auto& colors = impl_->colors[key];
      if (!colors) {
        auto linear = std::make_shared<std::vector<Eigen::Vector3f>>(mesh.colors.size());
        for (size_t v = 0; v < mesh.colors.size(); ++v) {
          for (int c = 0; c < 3; ++c) (*linear)[v](c) = srgb_to_linear(mesh.colors[v](c));
        }
        colors = std::move(linear);
      }
      item.linear_colors = colors.get();
    }
  }
  const FrameScene scene = labels_.frame_scene(instances, extras);
  FrameContext frame;
  frame.scene = &scene;
  frame.items = &items;
  frame.lighting = &lighting;
  frame.options = &options;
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
    frame.areas.push_back(g);
  }

  cv::Mat linear(camera.height, camera.width, CV_32FC3);
  auto* radiance = linear.ptr<float>(0);
  const int bands = (camera.height + 3) / 4;
  // Every 4 x 4 block is independent: the image does not depend on how bands are scheduled.
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& r) {
    for (int band = r.begin(); band != r.end(); ++band) {
      for (int u0 = 0; u0 < camera.width; u0 += 4) {
        render_block(frame, camera, u0, 4 * band, frame_seed, primary_hits, radiance);
      }
    }
  });
  return linear;
}

cv::Mat PbrRenderer::render(const Intrinsics& camera, const std::vector<GtInstance>& instances,
                            const std::vector<ExtraInstance>& extras,
                            const std::vector<Material>& materials, const Lighting& lighting,
                            const PbrOptions& options, uint64_t frame_seed,
                            const std::vector<RayHit>* primary_hits) const {
  return tone_map_to_bgr(render_linear(camera, instances, extras, materials, lighting, options,
                                       frame_seed, primary_hits),
                         options.exposure, options.tone_map);
}

cv::Mat tone_map_to_bgr(const cv::Mat& linear_rgb, float exposure, ToneMap tone_map) {
  RDPN_CHECK(linear_rgb.type() == CV_32FC3) << "linear image type " << linear_rgb.type();
  cv::Mat bgr(linear_rgb.rows, linear_rgb.cols, CV_8UC3);
  tbb::parallel_for(tbb::blocked_range<int>(0, linear_rgb.rows, 8), [&](const auto& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const auto* in = linear_rgb.ptr<cv::Vec3f>(v);
      auto* out = bgr.ptr<cv::Vec3b>(v);
      for (int u = 0; u < linear_rgb.cols; ++u) {
        for (int c = 0; c < 3; ++c) {
          float x = in[u][c] * exposure;
          if (!(x > 0.f)) x = 0.f;  // also NaN
          const float display = linear_to_srgb(std::min(tone(x, tone_map), 1.f));
          out[u][2 - c] = static_cast<uint8_t>(std::lround(display * 255.f));
        }
      }
    }
  });
  return bgr;
}

}  // namespace rdpn
