// The PBR integrator (pbr_renderer.h): the frame's meshes and lights, then 4 x 4 pixel blocks
// (16 ray lanes) rendered in parallel, sample by sample. One sample of a block traces the camera
// rays, shades their hits (emission, environment, direct light), optionally adds one diffuse
// bounce, and accumulates, stopping pixels early under adaptive sampling.
#include "render/appearance/pbr_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "render/appearance/pbr_brdf.h"
#include "render/appearance/pbr_frame.h"
#include "render/appearance/pbr_lights.h"
#include "render/appearance/pbr_rays.h"
#include "render/appearance/pbr_sampling.h"
#include "render/appearance/pbr_surface.h"
#include "render/util/error.h"
#include "render/util/random.h"

namespace rdpn {
namespace pbr {
namespace {

// How every block of a frame samples (from the options and the lighting).
struct SamplePlan {
  int spp;
  bool adaptive;
  bool progressive;  // options.progressive_samples
  int min_samples;
  Eigen::Vector3f background;  // what camera rays that hit nothing see
  Strata jitter_strata;        // samples 1..spp-1 inside the pixel
  Strata bounce_strata;        // the bounce direction of every sample

  explicit SamplePlan(const FrameContext& frame)
      : spp(std::max(1, frame.options->samples_per_pixel)),
        adaptive(frame.options->adaptive_threshold > 0.f && spp > 2),
        progressive(frame.options->progressive_samples),
        min_samples(std::min(std::max(frame.options->adaptive_min_samples, 2), spp)),
        background(frame.lighting->background.minCoeff() >= 0.f ? frame.lighting->background
                                                                : frame.lighting->environment),
        jitter_strata(spp - 1),
        bounce_strata(spp) {}
};

// The 16 pixels (lanes) of a 4 x 4 block: lane = 4 * (v - v0) + (u - u0). Their hash keys and
// stratum permutations, and what they have accumulated over their samples.
struct BlockPixels {
  bool in_image[16], done[16];
  bool edge[16];    // on a silhouette: never stopped early by adaptive sampling
  float error[16];  // standard error of the mean display luma at the last check (inf before)
  uint64_t keys[16];
  uint32_t jitter_perm[16], area_perm[16], bounce_perm[16], bounce_area_perm[16];
  size_t pixel_of[16];  // v * width + u
  Eigen::Vector3f sum[16];
  float luma_sum[16], luma_sq[16];
  int taken[16];
};

// One sample of a block's lanes: the rays, their hits and surfaces, the radiance it adds (out).
struct BlockSample {
  RayPacket16 rays;
  RayHit hits[16];
  Surface surfaces[16];
  bool active[16];
  Eigen::Vector3f dirs[16];
  Eigen::Vector3f out[16];
  Surface bounce_surfaces[16];
  bool bounce_active[16];
  Eigen::Vector3f bounce_weight[16];
};

BlockPixels block_pixels(const Intrinsics& camera, int u0, int v0, uint64_t frame_seed) {
  BlockPixels px;
  for (int lane = 0; lane < 16; ++lane) {
    const int u = u0 + (lane & 3), v = v0 + (lane >> 2);
    px.in_image[lane] = u < camera.width && v < camera.height;
    px.done[lane] = !px.in_image[lane];
    px.pixel_of[lane] = px.in_image[lane] ? static_cast<size_t>(v) * camera.width + u : 0;
    px.keys[lane] = mix64(frame_seed ^ mix64(px.pixel_of[lane] + 0x51ED2701ull));
    px.jitter_perm[lane] =
        static_cast<uint32_t>(hash3(px.keys[lane], 0, kPermutation + kPixelJitter));
    px.area_perm[lane] = static_cast<uint32_t>(hash3(px.keys[lane], 0, kPermutation + kAreaLight));
    px.bounce_perm[lane] = static_cast<uint32_t>(hash3(px.keys[lane], 0, kPermutation + kBounce));
    px.bounce_area_perm[lane] =
        static_cast<uint32_t>(hash3(px.keys[lane], 0, kPermutation + kBounceAreaLight));
    px.sum[lane].setZero();
    px.edge[lane] = false;
    px.error[lane] = std::numeric_limits<float>::infinity();
    px.luma_sum[lane] = px.luma_sq[lane] = 0.f;
    px.taken[lane] = 0;
  }
  return px;
}

// Camera rays of `sample` for the lanes not done: the pixel centre for sample 0, stratified
// jitter for the others; traced into s.hits (or, for sample 0, taken from `primary_hits`).
void trace_camera_rays(const FrameContext& frame, const SamplePlan& plan, const Intrinsics& camera,
                       int u0, int v0, int sample, const std::vector<RayHit>* primary_hits,
                       const BlockPixels& px, BlockSample& s) {
  const bool reuse = sample == 0 && primary_hits;
  for (int lane = 0; lane < 16; ++lane) {
    s.rays.valid[lane] = 0;
    s.hits[lane] = RayHit{};
    if (px.done[lane]) continue;
    const int u = u0 + (lane & 3), v = v0 + (lane >> 2);
    float dx = 0, dy = 0;
    if (sample > 0) {
      float x, y;
      sample_2d(plan.progressive, plan.jitter_strata, static_cast<uint32_t>(sample - 1),
                px.jitter_perm[lane],
                hash3(px.keys[lane], static_cast<uint64_t>(sample), kPixelJitter), x, y);
      dx = x - 0.5f;
      dy = y - 0.5f;
    }
    s.dirs[lane] = Eigen::Vector3f(static_cast<float>((u + dx - camera.cx) / camera.fx),
                                   static_cast<float>((v + dy - camera.cy) / camera.fy), 1.f);
    if (reuse) {
      s.hits[lane] = (*primary_hits)[px.pixel_of[lane]];
    } else {
      set_lane(s.rays, lane, Eigen::Vector3f::Zero(), s.dirs[lane],
               std::numeric_limits<float>::infinity());
    }
  }
  if (!reuse) frame.scene->intersect16(s.rays, s.hits, true);
}

// The radiance the camera rays' hits send back without light sampling (background, emission,
// environment) into s.out; their surfaces into s.surfaces, s.active where a ray hit.
void shade_camera_hits(const FrameContext& frame, const SamplePlan& plan, const BlockPixels& px,
                       BlockSample& s) {
  const PbrOptions& options = *frame.options;
  const Lighting& lighting = *frame.lighting;
  const std::vector<SceneItem>& items = *frame.items;
  for (int lane = 0; lane < 16; ++lane) {
    s.active[lane] = false;
    s.out[lane].setZero();
    if (px.done[lane]) continue;
    if (!s.hits[lane].hit()) {
      s.out[lane] = plan.background;
      continue;
    }
    const Surface& surface = s.surfaces[lane] = surface_at(
        items[s.hits[lane].instance], s.hits[lane], Eigen::Vector3f::Zero(), s.dirs[lane], false);
    s.active[lane] = true;
    s.out[lane] = surface.emission + specular_albedo(surface).cwiseProduct(lighting.environment);
    if (!options.indirect_bounce) s.out[lane] += surface.diffuse.cwiseProduct(lighting.environment);
  }
}

// One diffuse bounce of the active lanes, cosine-weighted, so the estimate is diffuse albedo *
// incoming: the environment where the bounce ray escapes, else what its hit sends back (emission,
// environment, direct light), added to s.out.
void add_bounce(const FrameContext& frame, const SamplePlan& plan, int sample,
                const BlockPixels& px, BlockSample& s) {
  const Lighting& lighting = *frame.lighting;
  const std::vector<SceneItem>& items = *frame.items;
  for (int lane = 0; lane < 16; ++lane) {
    s.rays.valid[lane] = 0;
    if (!s.active[lane]) continue;
    const Surface& surface = s.surfaces[lane];
    float x, y;
    sample_2d(plan.progressive, plan.bounce_strata, static_cast<uint32_t>(sample),
              px.bounce_perm[lane], hash3(px.keys[lane], static_cast<uint64_t>(sample), kBounce), x,
              y);
    const Eigen::Vector3f dir = cosine_direction(surface.ns, x, y);
    if (dir.dot(surface.ng) <= 0.f) continue;
    s.dirs[lane] = dir;
    set_lane(s.rays, lane, surface.p + surface.ng * ray_offset(surface.p), dir,
             std::numeric_limits<float>::infinity());
  }
  frame.scene->intersect16(s.rays, s.hits);
  for (int lane = 0; lane < 16; ++lane) {
    s.bounce_active[lane] = false;
    if (!s.rays.valid[lane]) continue;
    const Eigen::Vector3f& albedo = s.surfaces[lane].diffuse;
    if (!s.hits[lane].hit()) {
      s.out[lane] += albedo.cwiseProduct(lighting.environment);
      continue;
    }
    const Eigen::Vector3f org(s.rays.org_x[lane], s.rays.org_y[lane], s.rays.org_z[lane]);
    const Surface& b = s.bounce_surfaces[lane] =
        surface_at(items[s.hits[lane].instance], s.hits[lane], org, s.dirs[lane], true);
    s.bounce_active[lane] = true;
    s.bounce_weight[lane] = albedo;
    s.out[lane] += albedo.cwiseProduct(
        b.emission + (b.diffuse + specular_albedo(b)).cwiseProduct(lighting.environment));
  }
  add_direct16(frame, s.bounce_surfaces, s.bounce_active, s.bounce_weight, px.keys,
               px.bounce_area_perm, sample, kBounceAreaLight, s.out);
}

// Whether the pixel-centre hits `a` and `b` lie on different sides of a silhouette: another
// instance (or one ray misses), or a depth jump of more than 3 % (a fold of the same mesh).
bool across_silhouette(const RayHit& a, const RayHit& b) {
  if (a.instance != b.instance) return true;
  if (!a.hit()) return false;
  return std::abs(a.depth_mm - b.depth_mm) > 0.03f * std::min(a.depth_mm, b.depth_mm);
}

// Marks the lanes whose pixel-centre hit differs across a silhouette from one of its 8
// neighbours: from the whole image's `primary_hits` when given, else from the block's own
// sample-0 hits `block_hits` (neighbours inside the block only).
void mark_edges(const Intrinsics& camera, int u0, int v0, const std::vector<RayHit>* primary_hits,
                const RayHit* block_hits, BlockPixels& px) {
  for (int lane = 0; lane < 16; ++lane) {
    if (!px.in_image[lane]) continue;
    const int u = u0 + (lane & 3), v = v0 + (lane >> 2);
    const RayHit& centre = primary_hits ? (*primary_hits)[px.pixel_of[lane]] : block_hits[lane];
    for (int dv = -1; dv <= 1 && !px.edge[lane]; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int nu = u + du, nv = v + dv;
        if (nu < 0 || nv < 0 || nu >= camera.width || nv >= camera.height) continue;
        const RayHit* neighbour = nullptr;
        if (primary_hits) {
          neighbour = &(*primary_hits)[static_cast<size_t>(nv) * camera.width + nu];
        } else if (nu >= u0 && nu < u0 + 4 && nv >= v0 && nv < v0 + 4) {
          neighbour = &block_hits[4 * (nv - v0) + (nu - u0)];
        }
        if (neighbour && across_silhouette(centre, *neighbour)) {
          px.edge[lane] = true;
          break;
        }
      }
    }
  }
}

// Adds the sample's radiance to the lanes not done. Under adaptive sampling, at every check
// (after min_samples samples, then every 2) each lane's error is the standard error of its mean
// display luma, and a lane off the silhouettes is done once the largest error of its 3 x 3
// neighbourhood inside the block is at most the threshold (a noisy neighbour keeps it going: a
// pixel whose few samples happen to agree is not trusted alone).
void accumulate_sample(const PbrOptions& options, const SamplePlan& plan, const BlockSample& s,
                       BlockPixels& px) {
  bool check = false;
  for (int lane = 0; lane < 16; ++lane) {
    if (px.done[lane]) continue;
    px.sum[lane] += s.out[lane];
    const int n = ++px.taken[lane];
    if (!plan.adaptive) continue;
    const float y = display_luma(s.out[lane], options.exposure, options.tone_map);
    px.luma_sum[lane] += y;
    px.luma_sq[lane] += y * y;
    if (n < plan.min_samples || (n - plan.min_samples) % 2 != 0) continue;
    const float mean = px.luma_sum[lane] / static_cast<float>(n);
    const float variance = std::max(0.f, px.luma_sq[lane] / static_cast<float>(n) - mean * mean);
    px.error[lane] = std::sqrt(variance / static_cast<float>(n - 1));
    check = true;
  }
  if (!check) return;
  bool stop[16];
  for (int lane = 0; lane < 16; ++lane) {
    stop[lane] = false;
    if (px.done[lane] || px.edge[lane]) continue;
    const int lu = lane & 3, lv = lane >> 2;
    float worst = 0.f;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int nu = lu + du, nv = lv + dv;
        if (nu < 0 || nv < 0 || nu > 3 || nv > 3) continue;
        const int n = 4 * nv + nu;
        if (px.in_image[n]) worst = std::max(worst, px.error[n]);
      }
    }
    stop[lane] = worst <= options.adaptive_threshold;
  }
  for (int lane = 0; lane < 16; ++lane) px.done[lane] = px.done[lane] || stop[lane];
}

// The mean of each in-image lane's samples into `radiance` (RGB floats, row-major).
void write_block_radiance(const BlockPixels& px, float* radiance) {
  for (int lane = 0; lane < 16; ++lane) {
    if (!px.in_image[lane]) continue;
    float* rgb = radiance + 3 * px.pixel_of[lane];
    const float inv = 1.f / static_cast<float>(std::max(px.taken[lane], 1));
    for (int c = 0; c < 3; ++c) rgb[c] = px.sum[lane](c) * inv;
  }
}

// Renders the 4 x 4 block at (u0, v0) into `radiance` (RGB floats, row-major, image size).
void render_block(const FrameContext& frame, const Intrinsics& camera, int u0, int v0,
                  uint64_t frame_seed, const std::vector<RayHit>* primary_hits, float* radiance) {
  const SamplePlan plan(frame);
  BlockPixels px = block_pixels(camera, u0, v0, frame_seed);
  const Eigen::Vector3f ones = Eigen::Vector3f::Ones();
  Eigen::Vector3f unit_weight[16];
  for (auto& wgt : unit_weight) wgt = ones;

  BlockSample s;
  for (int sample = 0; sample < plan.spp; ++sample) {
    if (std::all_of(px.done, px.done + 16, [](bool d) { return d; })) break;
    trace_camera_rays(frame, plan, camera, u0, v0, sample, primary_hits, px, s);
    if (sample == 0 && plan.adaptive) mark_edges(camera, u0, v0, primary_hits, s.hits, px);
    shade_camera_hits(frame, plan, px, s);
    add_direct16(frame, s.surfaces, s.active, unit_weight, px.keys, px.area_perm, sample,
                 kAreaLight, s.out);
    if (frame.options->indirect_bounce) add_bounce(frame, plan, sample, px, s);
    accumulate_sample(*frame.options, plan, s, px);
  }
  write_block_radiance(px, radiance);
}

}  // namespace
}  // namespace pbr

struct PbrRenderer::Impl {
  std::mutex mutex;
  TextureCache files;
  // Keyed by obj_id (>= 0) or -(extra handle + 1).
  std::map<int64_t, std::shared_ptr<const TextureImage>> textures;
  std::map<int64_t, std::shared_ptr<const std::vector<Eigen::Vector3f>>> colors;

  // Points `item` (albedo kMesh) at its mesh's texture or linear vertex colours, loaded or
  // converted once per key. `index` is the scene index (names an embedded texture).
  void attach_mesh_albedo(pbr::SceneItem& item, int64_t key, int index);
};

void PbrRenderer::Impl::attach_mesh_albedo(pbr::SceneItem& item, int64_t key, int index) {
  const TriangleMesh& mesh = *item.mesh;
  std::lock_guard<std::mutex> lock(mutex);
  if (mesh.has_texture() && mesh.has_uvs()) {
    auto& texture = textures[key];
    if (!texture) {
      texture = mesh.texture.empty()
                    ? TextureImage::decode(mesh.embedded_texture,
                                           "mesh of scene index " + std::to_string(index))
                    : files.get(mesh.texture);
    }
    item.texture = texture.get();
  } else if (mesh.has_colors()) {
    auto& linear_colors = colors[key];
    if (!linear_colors) {
      auto linear = std::make_shared<std::vector<Eigen::Vector3f>>(mesh.colors.size());
      for (size_t v = 0; v < mesh.colors.size(); ++v) {
        for (int c = 0; c < 3; ++c) (*linear)[v](c) = srgb_to_linear(mesh.colors[v](c));
      }
      linear_colors = std::move(linear);
    }
    item.linear_colors = linear_colors.get();
  }
}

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
  std::vector<pbr::SceneItem> items(placed.size());
  for (size_t i = 0; i < placed.size(); ++i) {
    pbr::SceneItem& item = items[i];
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
    impl_->attach_mesh_albedo(item, key, index);
  }
  const FrameScene scene = labels_.frame_scene(instances, extras);
  pbr::FrameContext frame;
  frame.scene = &scene;
  frame.items = &items;
  frame.lighting = &lighting;
  frame.options = &options;
  frame.areas = pbr::area_geometries(lighting);

  cv::Mat linear(camera.height, camera.width, CV_32FC3);
  auto* radiance = linear.ptr<float>(0);
  const int bands = (camera.height + 3) / 4;
  // Every 4 x 4 block is independent: the image does not depend on how bands are scheduled.
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& r) {
    for (int band = r.begin(); band != r.end(); ++band) {
      for (int u0 = 0; u0 < camera.width; u0 += 4) {
        pbr::render_block(frame, camera, u0, 4 * band, frame_seed, primary_hits, radiance);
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

}  // namespace rdpn
