#pragma once
// Sensor effects applied to a rendered frame: a depth noise model of a structured-light or
// time-of-flight camera, and colour effects (noise, blur, JPEG). The clean depth of the label
// pass (LabelImage::depth_mm) stays untouched: these functions return new images.
//
// Depth model, per pixel with clean depth z (mm, camera z; 0 = none), in this order:
//   1. lateral noise: the pixel takes the clean depth of a neighbour displaced by a rounded
//      Gaussian offset (sigma lateral_sigma_px per axis): a no-op inside smooth surfaces, ragged
//      edges at depth discontinuities;
//   2. missing depth: dropped (0) with probability growing from 0 at grazing_start_deg to 1 at
//      grazing_end_deg of incidence (angle between the surface normal, estimated from the clean
//      depth, and the viewing ray), with dark_dropout where the colour's luma is below
//      dark_threshold, with specular_dropout where it is above specular_threshold (saturated
//      highlights), and at random with random_dropout;
//   3. axial noise: z += bias(z) + sigma(z, theta) * N(0, 1) with
//        bias(z)  = axial_bias_mm + axial_bias_per_m * z_m
//        sigma(z) = axial_sigma0_mm + axial_sigma1_mm_per_m * z_m
//                   + axial_sigma2_mm_per_m2 * (z_m - axial_ref_m)^2
//                   [+ angular term axial_angle_mm * theta^2 / (pi/2 - theta)^2 when enabled],
//      z_m = z / 1000 (Nguyen et al. 2012 form; defaults: Kinect-like structured light);
//   4. quantisation: structured light quantises disparity d = fx * baseline / z to steps of
//      disparity_step_px (step in depth ~ z^2 * step / (fx * baseline)); independently depth may
//      be rounded to multiples of depth_step_mm (ToF, or the PNG's depth_scale).
// All randomness is a hash of (seed, pixel, purpose): deterministic, independent of threads.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "render/geometry/camera.h"

namespace rdpn {

struct DepthNoiseModel {
  // 1. lateral
  double lateral_sigma_px = 0.5;
  // 2. missing depth
  double grazing_start_deg = 70, grazing_end_deg = 85;
  double dark_threshold = 0.04, dark_dropout = 0.5;  // luma in [0, 1] of the sRGB colour
  double specular_threshold = 0.98, specular_dropout = 0.8;
  double random_dropout = 0.0;
  // 3. axial
  double axial_bias_mm = 0, axial_bias_per_m = 0;
  double axial_sigma0_mm = 1.2, axial_sigma1_mm_per_m = 0, axial_sigma2_mm_per_m2 = 1.9;
  double axial_ref_m = 0.4;
  double axial_angle_mm = 0.1;  // 0 disables the angular term
  // 4. quantisation (0 disables either)
  double disparity_step_px = 1.0 / 8, baseline_mm = 75;
  double depth_step_mm = 0;
  // Valid range: depth outside [min_depth_mm, max_depth_mm] is reported missing.
  double min_depth_mm = 300, max_depth_mm = 5000;

  /// The Kinect-v1-like structured-light defaults above.
  static DepthNoiseModel structured_light();
  /// A time-of-flight camera: sigma grows linearly with depth, no disparity quantisation,
  /// 1 mm depth steps, more dropout on dark pixels.
  static DepthNoiseModel time_of_flight();
  /// No noise, no dropout, no quantisation (the identity, up to the valid range).
  static DepthNoiseModel none();

  double bias_mm(double z_mm) const;
  /// Axial standard deviation, mm, at depth z and incidence angle theta (radians).
  double sigma_mm(double z_mm, double theta_rad = 0) const;
};

/// Noisy depth (mm, 0 = missing), same layout as `clean_depth_mm` (row-major, camera size).
/// `bgr` (CV_8UC3, camera size) drives the dark and specular dropout; pass an empty Mat to skip.
std::vector<float> apply_depth_noise(const std::vector<float>& clean_depth_mm, const cv::Mat& bgr,
                                     const Intrinsics& camera, const DepthNoiseModel& model,
                                     uint64_t seed);

/// The pixels (row-major indices of `camera`'s image) whose clean depth apply_depth_noise reads
/// for pixel (u, v) without colour: its lateral source and that source's four neighbours inside
/// the image (its incidence cosine's). Appended to `pixels`.
void depth_noise_reads(const Intrinsics& camera, const DepthNoiseModel& model, uint64_t seed, int u,
                       int v, std::vector<int>& pixels);

/// apply_depth_noise(clean_depth_mm, cv::Mat(), camera, model, seed) at pixel (u, v) alone,
/// bit for bit, reading `clean_depth_mm` (row-major, the camera's size) only at the pixels
/// depth_noise_reads names: a few pixels of a sparse map cost a few pixels' work.
float depth_noise_at(const std::vector<float>& clean_depth_mm, const Intrinsics& camera,
                     const DepthNoiseModel& model, uint64_t seed, int u, int v);

/// Cosine of the incidence angle per pixel (0 where there is no depth), from surface normals
/// estimated from the clean depth map (one-sided differences towards the closer neighbour).
std::vector<float> incidence_cosines(const std::vector<float>& depth_mm, const Intrinsics& camera);

struct ColorEffects {
  double noise_sigma = 0;    // additive Gaussian noise, in 8-bit levels, per channel
  double shot_noise = 0;     // signal-dependent: sigma = shot_noise * sqrt(value) (8-bit levels)
  double blur_sigma_px = 0;  // Gaussian blur (defocus); 0 = off
  int jpeg_quality = 0;      // JPEG encode/decode round trip at this quality (1..100); 0 = off
};

/// The colour effects in the order blur, noise, JPEG, on a CV_8UC3 image; returns a new image.
cv::Mat apply_color_effects(const cv::Mat& bgr, const ColorEffects& effects, uint64_t seed);
cv::Mat apply_color_noise(const cv::Mat& bgr, double noise_sigma, double shot_noise, uint64_t seed);
cv::Mat apply_blur(const cv::Mat& bgr, double sigma_px);
cv::Mat jpeg_round_trip(const cv::Mat& bgr, int quality);

}  // namespace rdpn
