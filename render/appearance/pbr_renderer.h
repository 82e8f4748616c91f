#pragma once
// Physically based RGB rendering of a frame (the recipes' appearance): GGX microfacet specular
// plus Lambert diffuse, point lights and rectangular area lights with shadow rays (soft shadows),
// a uniform environment (ambient) term, optionally one bounce of indirect light; N samples per
// pixel, tone mapping and the sRGB curve.
//
// Consistency with the labels: sample 0 of every pixel is the pixel-centre ray (the label pass's
// ray, DESIGN.md section 3); samples 1..N-1 are jittered inside the pixel, from an Owen-scrambled
// Sobol sequence (or a stratified near-square grid) seeded by a hash of (frame_seed, pixel).
// Anti-aliasing feeds the RGB image only. Each pixel's value depends only on the scene, its own
// hashes and the options: results are byte-identical whatever the thread count.
//
// Units and frames: millimetres, OpenCV camera frame (x right, y down, z forward); every light
// is given in the camera frame. Radiance is linear RGB in arbitrary but consistent units: a
// white Lambertian surface (albedo 1) facing a point light of intensity I at distance d metres
// reflects radiance I / (pi d^2); facing an area light of radiance L that fills its hemisphere,
// radiance L. The camera sees exposure * radiance before tone mapping.
//
// Surfaces are two-sided (normals are turned towards the incoming ray): interpolated vertex
// normals where the mesh has them, geometric ones otherwise, both taken to the camera frame by
// R * scale^-1 (the inverse transpose of an extra's scaled placement). Material::emission is seen
// by camera and bounce rays but does not light other surfaces (it is not sampled as a light).
// Bounce hits on procedural textures use the texture's mean colour.
//
// The integrator is pbr_renderer.cc; its pieces are internal headers of this folder: sampling
// (pbr_sampling.h), surfaces (pbr_surface.h), the BRDF (pbr_brdf.h), lights and shadow rays
// (pbr_lights.h); tone mapping is tone_mapping.h (ToneMap, tone_map_to_bgr).
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "render/appearance/materials.h"
#include "render/appearance/tone_mapping.h"
#include "render/geometry/camera.h"
#include "render/io/bop_io.h"
#include "render/raycast/label_renderer.h"

namespace rdpn {

struct PointLight {
  Eigen::Vector3d position_cam_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3f color{1.f, 1.f, 1.f};  // linear RGB, multiplies intensity
  float intensity = 1.f;                 // radiant intensity: irradiance I cos / d_m^2
};

/// A one-sided rectangular emitter: points corner + a * edge_u + b * edge_v, a, b in [0, 1],
/// emitting radiance `radiance` on the side of edge_u x edge_v (set two_sided for both).
/// Shadow rays sample it stratified per pixel sample (soft shadows). Camera rays do not see it.
struct AreaLight {
  Eigen::Vector3d corner_cam_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d edge_u_mm = Eigen::Vector3d::UnitX();
  Eigen::Vector3d edge_v_mm = Eigen::Vector3d::UnitY();
  Eigen::Vector3f radiance{1.f, 1.f, 1.f};  // linear RGB
  bool two_sided = false;

  /// An emitter of size width x height mm centred at centre, facing along `normal` (unit).
  static AreaLight facing(const Eigen::Vector3d& centre_cam_mm, const Eigen::Vector3d& normal,
                          double width_mm, double height_mm, const Eigen::Vector3f& radiance);
};

struct Lighting {
  std::vector<PointLight> point_lights;
  std::vector<AreaLight> area_lights;
  // Uniform environment radiance (linear RGB): the ambient term on every surface and the colour
  // of camera rays that hit nothing. Without indirect_bounce it is unoccluded (surface reflects
  // albedo * environment); with it, bounce rays that escape the scene see it (ambient occlusion).
  Eigen::Vector3f environment{0.05f, 0.05f, 0.05f};
  // Optional background colour for camera rays that hit nothing (linear RGB); environment if < 0.
  Eigen::Vector3f background{-1.f, -1.f, -1.f};
};

struct PbrOptions {
  int samples_per_pixel = 16;    // >= 1; sample 0 is the pixel centre
  bool indirect_bounce = false;  // one diffuse bounce per sample (lit directly + environment)
  bool shadows = true;           // shadow rays for point and area lights
  int area_light_samples = 1;    // shadow rays per area light per pixel sample
  // How area lights are sampled (both estimators converge to the same image):
  // analytic_diffuse: the Lambert term of each area light is its exact unshadowed integral
  // (Lambert's polygon formula) plus a sampled correction for the light's hidden part (a control
  // variate), so fully lit diffuse surfaces are free of noise and only shadows and the specular
  // lobe are sampled; false: the whole BRDF is sampled through the shadow rays.
  // solid_angle_sampling: rectangular lights are sampled uniformly in the solid angle they
  // subtend (Urena et al. 2013), else uniformly by area.
  // specular_mis: the GGX lobe's light from area lights is sampled twice, by a point on the
  // light and by a reflection drawn from the lobe (one more shadow ray where it meets the
  // light), weighted by multiple importance sampling (Veach's power heuristic): glossy
  // highlights of large lights are then nearly free of noise.
  // progressive_samples: every 2-D sample stream of a pixel (jitter, area lights, lobe,
  // bounce) is an Owen-scrambled Sobol sequence, stratified at every power-of-two prefix (what a
  // pixel stopped early by adaptive sampling needs); false: a hashed permutation of a near-square
  // grid of samples_per_pixel cells (stratified only as a whole).
  bool progressive_samples = true;
  bool analytic_diffuse = true;
  bool solid_angle_sampling = false;
  bool specular_mis = false;
  float exposure = 1.f;  // multiplies radiance before tone mapping
  ToneMap tone_map = ToneMap::kAces;
  // Adaptive sampling (as Cycles' noise threshold): a pixel stops taking samples once the
  // standard error of the mean display luma (after exposure, tone map and sRGB curve, in [0, 1])
  // of every pixel of its 3 x 3 neighbourhood inside its 4 x 4 block is at most
  // adaptive_threshold; checked after adaptive_min_samples samples (at least 2), then every 2.
  // Pixels on a silhouette (a neighbour's pixel-centre ray hits another instance, misses, or
  // lands more than 3 % nearer or farther) always take samples_per_pixel samples.
  // 0 = off: every pixel takes samples_per_pixel samples. Depends only on the block's own
  // samples and the pixel-centre hits, so results stay independent of the thread count.
  float adaptive_threshold = 0.f;
  int adaptive_min_samples = 8;
};

/// The PBR renderer of a LabelRenderer's scenes. Holds the texture images of meshes (loaded
/// once, on first use, thread-safe). Keeps `labels` by reference: it must outlive this object.
/// render / render_linear are const and may run concurrently; each is parallel inside (TBB).
/// A mesh texture that cannot be read throws rdpn::Error naming the file.
class PbrRenderer {
 public:
  explicit PbrRenderer(const LabelRenderer& labels);
  ~PbrRenderer();
  PbrRenderer(PbrRenderer&&) noexcept;

  /// CV_8UC3 BGR image of the frame: tone_map_to_bgr(render_linear(...)).
  /// `materials` has one entry per scene index (instances then extras); missing entries (a
  /// shorter vector) default to Material{} (the mesh's own colours, roughness 0.5).
  /// `primary_hits` (optional, e.g. RenderedFrame::hits of the same frame) are reused for
  /// sample 0 instead of tracing the pixel-centre rays again.
  cv::Mat render(const Intrinsics& camera, const std::vector<GtInstance>& instances,
                 const std::vector<ExtraInstance>& extras, const std::vector<Material>& materials,
                 const Lighting& lighting, const PbrOptions& options, uint64_t frame_seed,
                 const std::vector<RayHit>* primary_hits = nullptr) const;

  /// Linear radiance before exposure and tone mapping: CV_32FC3, RGB order, the mean over the
  /// pixel's samples (for tests and HDR output).
  cv::Mat render_linear(const Intrinsics& camera, const std::vector<GtInstance>& instances,
                        const std::vector<ExtraInstance>& extras,
                        const std::vector<Material>& materials, const Lighting& lighting,
                        const PbrOptions& options, uint64_t frame_seed,
                        const std::vector<RayHit>* primary_hits = nullptr) const;

  const LabelRenderer& labels() const { return labels_; }

 private:
  struct Impl;
  const LabelRenderer& labels_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rdpn
