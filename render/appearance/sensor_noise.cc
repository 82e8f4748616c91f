#include "render/appearance/sensor_noise.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "render/util/error.h"
#include "render/util/random.h"

namespace rdpn {
namespace {

constexpr double kPi = 3.14159265358979323846;

enum Purpose : uint64_t {
  kLateral = 1,
  kGrazing = 2,
  kDark = 3,
  kSpecular = 4,
  kRandom = 5,
  kAxial = 6,
  kColor = 7,
};

inline uint64_t pixel_hash(uint64_t seed, size_t pixel, uint64_t purpose) {
  return mix64(mix64(seed ^ (purpose * 0xD1B54A32D192ED03ull)) ^ static_cast<uint64_t>(pixel));
}

// Uniform in (0, 1) from the high 53 bits.
inline double uniform_open(uint64_t h) {
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

// Two independent standard normals (Box-Muller) from one hash.
inline void two_normals(uint64_t h, double& a, double& b) {
  const double u1 = uniform_open(h);
  const double u2 = uniform_open(mix64(h ^ 0x94D049BB133111EBull));
  const double r = std::sqrt(-2.0 * std::log(u1));
  a = r * std::cos(2 * kPi * u2);
  b = r * std::sin(2 * kPi * u2);
}

inline double normal(uint64_t h) {
  double a, b;
  two_normals(h, a, b);
  return a;
}

// Luma in [0, 1] of an 8-bit BGR pixel (Rec. 709 weights on the display values).
inline double luma(const cv::Vec3b& bgr) {
  return (0.0722 * bgr[0] + 0.7152 * bgr[1] + 0.2126 * bgr[2]) / 255.0;
}

}  // namespace

DepthNoiseModel DepthNoiseModel::structured_light() {
  return DepthNoiseModel{};
}

DepthNoiseModel DepthNoiseModel::time_of_flight() {
  DepthNoiseModel model;
  model.lateral_sigma_px = 0.3;
  model.grazing_start_deg = 75;
  model.grazing_end_deg = 88;
  model.dark_threshold = 0.08;
  model.dark_dropout = 0.8;
  model.specular_dropout = 0.5;
  model.axial_sigma0_mm = 1.0;
  model.axial_sigma1_mm_per_m = 1.5;
  model.axial_sigma2_mm_per_m2 = 0;
  model.axial_angle_mm = 0.05;
  model.disparity_step_px = 0;
  model.depth_step_mm = 1;
  model.min_depth_mm = 200;
  model.max_depth_mm = 4000;
  return model;
}

DepthNoiseModel DepthNoiseModel::none() {
  DepthNoiseModel model;
  model.lateral_sigma_px = 0;
  model.grazing_start_deg = 90;
  model.grazing_end_deg = 90;
  model.dark_dropout = 0;
  model.specular_dropout = 0;
  model.random_dropout = 0;
  model.axial_sigma0_mm = model.axial_sigma1_mm_per_m = model.axial_sigma2_mm_per_m2 = 0;
  model.axial_angle_mm = 0;
  model.disparity_step_px = 0;
  model.depth_step_mm = 0;
  model.min_depth_mm = 0;
  model.max_depth_mm = std::numeric_limits<double>::infinity();
  return model;
}

double DepthNoiseModel::bias_mm(double z_mm) const {
  return axial_bias_mm + axial_bias_per_m * z_mm / 1000.0;
}

double DepthNoiseModel::sigma_mm(double z_mm, double theta_rad) const {
  const double z_m = z_mm / 1000.0;
  double sigma = axial_sigma0_mm + axial_sigma1_mm_per_m * z_m +
                 axial_sigma2_mm_per_m2 * (z_m - axial_ref_m) * (z_m - axial_ref_m);
  if (axial_angle_mm > 0) {
    const double theta = std::clamp(theta_rad, 0.0, 89.0 * kPi / 180.0);
    const double ratio = theta / (kPi / 2 - theta);
    sigma += axial_angle_mm * ratio * ratio;
  }
  return std::max(sigma, 0.0);
}

namespace {

// Cosine of the incidence angle at pixel (u, v) of a depth map (row-major, the camera's size,
// mm), read only at (u, v) and its four neighbours inside the image; 0 where there is no depth.
float incidence_cosine_at(const std::vector<float>& depth_mm, const Intrinsics& camera, int u,
                          int v) {
  const int w = camera.width, h = camera.height;
  auto depth = [&](int pu, int pv) -> double {
    if (pu < 0 || pv < 0 || pu >= w || pv >= h) return 0;
    return depth_mm[static_cast<size_t>(pv) * w + pu];
  };
  auto point = [&](int pu, int pv) {
    return camera.back_project(pu, pv, depth_mm[static_cast<size_t>(pv) * w + pu]);
  };
  const double z = depth(u, v);
  if (z <= 0) return 0.f;
  // One-sided difference towards the neighbour closer in depth (the same surface, unless both
  // are across an edge).
  auto tangent = [&](int du, int dv, Eigen::Vector3d& out) {
    const double zf = depth(u + du, v + dv), zb = depth(u - du, v - dv);
    const bool f = zf > 0, b = zb > 0;
    if (!f && !b) return false;
    if (f && (!b || std::abs(zf - z) <= std::abs(zb - z))) {
      out = point(u + du, v + dv) - point(u, v);
    } else {
      out = point(u, v) - point(u - du, v - dv);
    }
    return true;
  };
  Eigen::Vector3d tu, tv;
  float cosine = 1.f;
  if (tangent(1, 0, tu) && tangent(0, 1, tv)) {
    const Eigen::Vector3d n = tu.cross(tv);
    const Eigen::Vector3d ray = camera.ray_direction_z1(u, v);
    const double norm = n.norm() * ray.norm();
    if (norm > 0) cosine = static_cast<float>(std::abs(n.dot(ray)) / norm);
  }
  return cosine;
}

// Step 1 of the model: the pixel whose clean depth (and incidence) pixel (u, v) reads.
void lateral_source(const Intrinsics& camera, const DepthNoiseModel& model, uint64_t seed, int u,
                    int v, int& su, int& sv) {
  su = u;
  sv = v;
  if (model.lateral_sigma_px <= 0) return;
  const size_t pixel = static_cast<size_t>(v) * camera.width + u;
  double nu, nv;
  two_normals(pixel_hash(seed, pixel, kLateral), nu, nv);
  su = std::clamp(u + static_cast<int>(std::lround(nu * model.lateral_sigma_px)), 0,
                  camera.width - 1);
  sv = std::clamp(v + static_cast<int>(std::lround(nv * model.lateral_sigma_px)), 0,
                  camera.height - 1);
}

// Steps 2 to 4 at pixel (u, v), whose lateral source has clean depth z and incidence cosine
// `cosine`; `bgr` (empty: no colour) drives the dark and specular dropout. 0 = missing.
float noisy_depth(double z, float cosine, const cv::Mat& bgr, const Intrinsics& camera,
                  const DepthNoiseModel& model, uint64_t seed, int u, int v) {
  if (!(z > 0)) return 0.f;
  const size_t pixel = static_cast<size_t>(v) * camera.width + u;
  // 2. missing depth.
  const double grazing_span = model.grazing_end_deg - model.grazing_start_deg;
  const double theta = std::acos(std::clamp(static_cast<double>(cosine), 0.0, 1.0));
  const double theta_deg = theta * 180.0 / kPi;
  double p_grazing = 0;
  if (grazing_span > 0) {
    p_grazing = std::clamp((theta_deg - model.grazing_start_deg) / grazing_span, 0.0, 1.0);
  } else if (theta_deg >= model.grazing_end_deg) {
    p_grazing = 1;
  }
  if (p_grazing > 0 && uniform_open(pixel_hash(seed, pixel, kGrazing)) < p_grazing) return 0.f;
  if (!bgr.empty()) {
    const double y = luma(bgr.at<cv::Vec3b>(v, u));
    if (y < model.dark_threshold &&
        uniform_open(pixel_hash(seed, pixel, kDark)) < model.dark_dropout) {
      return 0.f;
    }
    if (y > model.specular_threshold &&
        uniform_open(pixel_hash(seed, pixel, kSpecular)) < model.specular_dropout) {
      return 0.f;
    }
  }
  if (model.random_dropout > 0 &&
      uniform_open(pixel_hash(seed, pixel, kRandom)) < model.random_dropout) {
    return 0.f;
  }
  // 3. axial noise.
  double noisy_z =
      z + model.bias_mm(z) + model.sigma_mm(z, theta) * normal(pixel_hash(seed, pixel, kAxial));
  // 4. quantisation.
  if (model.disparity_step_px > 0 && model.baseline_mm > 0 && noisy_z > 0) {
    const double fb = camera.fx * model.baseline_mm;
    const double steps = std::round(fb / noisy_z / model.disparity_step_px);
    noisy_z = steps > 0 ? fb / (steps * model.disparity_step_px) : 0;
  }
  if (model.depth_step_mm > 0) {
    noisy_z = std::round(noisy_z / model.depth_step_mm) * model.depth_step_mm;
  }
  if (noisy_z < model.min_depth_mm || noisy_z > model.max_depth_mm || !(noisy_z > 0)) return 0.f;
  return static_cast<float>(noisy_z);
}

}  // namespace

std::vector<float> incidence_cosines(const std::vector<float>& depth_mm, const Intrinsics& camera) {
  const int w = camera.width, h = camera.height;
  RDPN_CHECK(depth_mm.size() == static_cast<size_t>(w) * h) << "depth map size";
  std::vector<float> cosines(depth_mm.size(), 0.f);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        cosines[static_cast<size_t>(v) * w + u] = incidence_cosine_at(depth_mm, camera, u, v);
      }
    }
  });
  return cosines;
}

std::vector<float> apply_depth_noise(const std::vector<float>& clean_depth_mm, const cv::Mat& bgr,
                                     const Intrinsics& camera, const DepthNoiseModel& model,
                                     uint64_t seed) {
  const int w = camera.width, h = camera.height;
  RDPN_CHECK(clean_depth_mm.size() == static_cast<size_t>(w) * h) << "depth map size";
  if (!bgr.empty()) {
    RDPN_CHECK(bgr.type() == CV_8UC3 && bgr.cols == w && bgr.rows == h) << "colour image";
  }
  const std::vector<float> cosines = incidence_cosines(clean_depth_mm, camera);
  std::vector<float> noisy(clean_depth_mm.size(), 0.f);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        int su, sv;
        lateral_source(camera, model, seed, u, v, su, sv);
        const size_t source = static_cast<size_t>(sv) * w + su;
        noisy[static_cast<size_t>(v) * w + u] =
            noisy_depth(clean_depth_mm[source], cosines[source], bgr, camera, model, seed, u, v);
      }
    }
  });
  return noisy;
}

void depth_noise_reads(const Intrinsics& camera, const DepthNoiseModel& model, uint64_t seed, int u,
                       int v, std::vector<int>& pixels) {
  int su, sv;
  lateral_source(camera, model, seed, u, v, su, sv);
  pixels.push_back(sv * camera.width + su);
  constexpr int kNeighbours[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (const auto& d : kNeighbours) {
    const int nu = su + d[0], nv = sv + d[1];
    if (nu >= 0 && nv >= 0 && nu < camera.width && nv < camera.height) {
      pixels.push_back(nv * camera.width + nu);
    }
  }
}

float depth_noise_at(const std::vector<float>& clean_depth_mm, const Intrinsics& camera,
                     const DepthNoiseModel& model, uint64_t seed, int u, int v) {
  RDPN_CHECK(clean_depth_mm.size() == static_cast<size_t>(camera.width) * camera.height)
      << "depth map size";
  RDPN_CHECK(u >= 0 && v >= 0 && u < camera.width && v < camera.height)
      << "pixel " << u << ", " << v;
  int su, sv;
  lateral_source(camera, model, seed, u, v, su, sv);
  const double z = clean_depth_mm[static_cast<size_t>(sv) * camera.width + su];
  return noisy_depth(z, incidence_cosine_at(clean_depth_mm, camera, su, sv), cv::Mat(), camera,
                     model, seed, u, v);
}

cv::Mat apply_color_noise(const cv::Mat& bgr, double noise_sigma, double shot_noise,
                          uint64_t seed) {
  RDPN_CHECK(bgr.type() == CV_8UC3) << "colour image type " << bgr.type();
  cv::Mat out = bgr.clone();
  if (noise_sigma <= 0 && shot_noise <= 0) return out;
  const int w = bgr.cols;
  tbb::parallel_for(tbb::blocked_range<int>(0, bgr.rows, 8), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v != r.end(); ++v) {
      auto* row = out.ptr<cv::Vec3b>(v);
      for (int u = 0; u < w; ++u) {
        const size_t pixel = static_cast<size_t>(v) * w + u;
        const uint64_t h = pixel_hash(seed, pixel, kColor);
        double n[4];
        two_normals(h, n[0], n[1]);
        two_normals(mix64(h + 1), n[2], n[3]);
        for (int c = 0; c < 3; ++c) {
          const double value = row[u][c];
          const double sigma =
              std::sqrt(noise_sigma * noise_sigma + shot_noise * shot_noise * value);
          row[u][c] = cv::saturate_cast<uint8_t>(std::lround(value + sigma * n[c]));
        }
      }
    }
  });
  return out;
}

cv::Mat apply_blur(const cv::Mat& bgr, double sigma_px) {
  if (sigma_px <= 0) return bgr.clone();
  cv::Mat out;
  cv::GaussianBlur(bgr, out, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REFLECT101);
  return out;
}

cv::Mat jpeg_round_trip(const cv::Mat& bgr, int quality) {
  if (quality <= 0) return bgr.clone();
  RDPN_CHECK(quality <= 100) << "JPEG quality " << quality;
  std::vector<uint8_t> bytes;
  const std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, quality};
  RDPN_CHECK(cv::imencode(".jpg", bgr, bytes, params)) << "JPEG encoding failed";
  cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
  RDPN_CHECK(!decoded.empty()) << "JPEG decoding failed";
  return decoded;
}

cv::Mat apply_color_effects(const cv::Mat& bgr, const ColorEffects& effects, uint64_t seed) {
  cv::Mat image = apply_blur(bgr, effects.blur_sigma_px);
  image = apply_color_noise(image, effects.noise_sigma, effects.shot_noise, seed);
  return jpeg_round_trip(image, effects.jpeg_quality);
}

}  // namespace rdpn
