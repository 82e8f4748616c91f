// The depth noise model: axial error statistics at two depths, incidence-dependent spread,
// missing depth at grazing angles and on dark / saturated pixels, quantisation steps, lateral
// noise at edges, determinism; and the colour effects.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <set>

#include "render/appearance/sensor_noise.h"

namespace rdpn {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Depth map of the plane n . X = c (camera frame, n unit) seen by `camera`.
std::vector<float> plane_depth(const Intrinsics& camera, const Eigen::Vector3d& n, double c) {
  std::vector<float> depth(static_cast<size_t>(camera.width) * camera.height, 0.f);
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const double denom = n.dot(camera.ray_direction_z1(u, v));
      if (denom > 1e-9)
        depth[static_cast<size_t>(v) * camera.width + u] = static_cast<float>(c / denom);
    }
  }
  return depth;
}

// Mean and standard deviation of (noisy - clean) over pixels with both.
void error_stats(const std::vector<float>& clean, const std::vector<float>& noisy, double& mean,
                 double& sd, size_t& count) {
  double sum = 0, sq = 0;
  count = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    if (clean[i] <= 0 || noisy[i] <= 0) continue;
    const double e = static_cast<double>(noisy[i]) - clean[i];
    sum += e;
    sq += e * e;
    ++count;
  }
  mean = sum / count;
  sd = std::sqrt(sq / count - mean * mean);
}

DepthNoiseModel axial_only() {
  DepthNoiseModel model = DepthNoiseModel::structured_light();
  model.lateral_sigma_px = 0;
  model.grazing_start_deg = model.grazing_end_deg = 90;
  model.dark_dropout = model.specular_dropout = model.random_dropout = 0;
  model.disparity_step_px = 0;
  model.depth_step_mm = 0;
  model.axial_angle_mm = 0;
  return model;
}

TEST(SensorNoise, AxialErrorMeanAndSpreadMatchTheModelAtTwoDepths) {
  const Intrinsics camera = Intrinsics::lmo();
  DepthNoiseModel model = axial_only();
  model.axial_bias_mm = 0.5;
  model.axial_bias_per_m = 2.0;  // mean error 0.5 + 2 z_m mm
  double previous_sd = 0;
  for (double z : {600.0, 1800.0}) {
    const std::vector<float> clean(static_cast<size_t>(camera.width) * camera.height,
                                   static_cast<float>(z));
    const std::vector<float> noisy = apply_depth_noise(clean, cv::Mat(), camera, model, 21);
    double mean, sd;
    size_t count;
    error_stats(clean, noisy, mean, sd, count);
    ASSERT_EQ(count, clean.size()) << "no dropout in this model";
    const double expected_sd = model.sigma_mm(z);
    // Kinect-like: 1.2 + 1.9 (z_m - 0.4)^2 mm -> 1.276 mm at 0.6 m, 4.936 mm at 1.8 m.
    EXPECT_NEAR(expected_sd, 1.2 + 1.9 * (z / 1000 - 0.4) * (z / 1000 - 0.4), 1e-12);
    EXPECT_NEAR(mean, model.bias_mm(z), 5 * expected_sd / std::sqrt(count)) << "z " << z;
    EXPECT_NEAR(sd, expected_sd, 0.01 * expected_sd) << "z " << z;
    EXPECT_GT(sd, previous_sd);
    previous_sd = sd;
  }
}

TEST(SensorNoise, SpreadGrowsWithIncidenceAngleAsModelled) {
  const Intrinsics camera = Intrinsics::lmo();
  DepthNoiseModel model = axial_only();
  model.axial_angle_mm = 0.5;
  // A plane tilted 60 degrees about the y axis, 900 mm away on the axis.
  const double tilt = 60 * kPi / 180;
  const Eigen::Vector3d n(-std::sin(tilt), 0, std::cos(tilt));
  const std::vector<float> clean = plane_depth(camera, n, 900 * std::cos(tilt));
  const std::vector<float> noisy = apply_depth_noise(clean, cv::Mat(), camera, model, 5);
  // Normalised errors (e - bias) / sigma(z, theta) of every pixel: unit variance.
  double sq = 0;
  size_t count = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const size_t i = static_cast<size_t>(v) * camera.width + u;
      if (clean[i] <= 0 || noisy[i] <= 0) continue;
      const Eigen::Vector3d ray = camera.ray_direction_z1(u, v).normalized();
      const double theta = std::acos(std::abs(ray.dot(n)));
      const double e = (static_cast<double>(noisy[i]) - clean[i] - model.bias_mm(clean[i])) /
                       model.sigma_mm(clean[i], theta);
      sq += e * e;
      ++count;
    }
  }
  ASSERT_GT(count, 200000u);
  EXPECT_NEAR(std::sqrt(sq / count), 1.0, 0.01);
  EXPECT_GT(model.sigma_mm(900, tilt), 1.2 * model.sigma_mm(900, 0));
}

TEST(SensorNoise, GrazingAnglesLoseTheirDepth) {
  // A narrow field of view so that the incidence angle is nearly the same at every pixel.
  Intrinsics camera = Intrinsics::lmo();
  camera.width = 32;
  camera.height = 24;
  camera.cx = 15.5;
  camera.cy = 11.5;
  DepthNoiseModel model = DepthNoiseModel::none();
  model.grazing_start_deg = 70;
  model.grazing_end_deg = 85;
  auto missing_fraction = [&](double tilt_deg) {
    const double tilt = tilt_deg * kPi / 180;
    const Eigen::Vector3d n(-std::sin(tilt), 0, std::cos(tilt));
    const std::vector<float> clean = plane_depth(camera, n, 800 * std::cos(tilt));
    size_t valid = 0, missing = 0;
    for (uint64_t seed = 0; seed < 20; ++seed) {
      const std::vector<float> noisy = apply_depth_noise(clean, cv::Mat(), camera, model, seed);
      for (size_t i = 0; i < clean.size(); ++i) {
        if (clean[i] <= 0) continue;
        ++valid;
        missing += noisy[i] == 0;
      }
    }
    return static_cast<double>(missing) / valid;
  };
  EXPECT_EQ(missing_fraction(30), 0.0);
  EXPECT_EQ(missing_fraction(88), 1.0);
  EXPECT_NEAR(missing_fraction(77.5), 0.5, 0.1);
  // The estimated incidence of a fronto-parallel plane is 0 (cosine 1) at the centre.
  const std::vector<float> flat = plane_depth(camera, Eigen::Vector3d::UnitZ(), 800);
  EXPECT_NEAR(incidence_cosines(flat, camera)[12 * 32 + 16], 1.0, 1e-3);
}

TEST(SensorNoise, DarkAndSaturatedPixelsDropOut) {
  Intrinsics camera = Intrinsics::lmo();
  DepthNoiseModel model = DepthNoiseModel::none();
  model.dark_threshold = 0.05;
  model.dark_dropout = 0.3;
  model.specular_threshold = 0.98;
  model.specular_dropout = 0.8;
  const std::vector<float> clean(static_cast<size_t>(camera.width) * camera.height, 700.f);
  // Left third black, middle third mid grey, right third white.
  cv::Mat bgr(camera.height, camera.width, CV_8UC3, cv::Scalar(128, 128, 128));
  bgr.colRange(0, camera.width / 3).setTo(cv::Scalar(0, 0, 0));
  bgr.colRange(2 * camera.width / 3, camera.width).setTo(cv::Scalar(255, 255, 255));
  const std::vector<float> noisy = apply_depth_noise(clean, bgr, camera, model, 8);
  double region_missing[3] = {0, 0, 0}, region_count[3] = {0, 0, 0};
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const int region = u < camera.width / 3 ? 0 : (u < 2 * camera.width / 3 ? 1 : 2);
      region_count[region] += 1;
      region_missing[region] += noisy[static_cast<size_t>(v) * camera.width + u] == 0;
    }
  }
  EXPECT_NEAR(region_missing[0] / region_count[0], 0.3, 0.01);
  EXPECT_EQ(region_missing[1], 0.0);
  EXPECT_NEAR(region_missing[2] / region_count[2], 0.8, 0.01);
  // Without the colour image, nothing is dropped.
  const std::vector<float> colourless = apply_depth_noise(clean, cv::Mat(), camera, model, 8);
  EXPECT_EQ(colourless, clean);
}

TEST(SensorNoise, DisparityQuantisationStepGrowsWithDepthSquared) {
  const Intrinsics camera = Intrinsics::lmo();
  DepthNoiseModel model = axial_only();
  model.disparity_step_px = 1.0 / 8;
  model.baseline_mm = 75;
  const double fb = camera.fx * model.baseline_mm;
  for (double z : {800.0, 2000.0}) {
    const std::vector<float> clean(static_cast<size_t>(camera.width) * camera.height,
                                   static_cast<float>(z));
    const std::vector<float> noisy = apply_depth_noise(clean, cv::Mat(), camera, model, 2);
    std::set<float> levels;
    for (float value : noisy) {
      ASSERT_GT(value, 0.f);
      // Every output is fx b / (k step) for an integer k.
      const double k = fb / value / model.disparity_step_px;
      ASSERT_NEAR(k, std::round(k), 1e-3) << value;
      levels.insert(value);
    }
    ASSERT_GE(levels.size(), 3u);
    // The step between neighbouring levels near z: z^2 step / (fx b).
    const double expected_step = z * z * model.disparity_step_px / fb;
    const auto above = levels.lower_bound(static_cast<float>(z));
    ASSERT_NE(above, levels.end());
    ASSERT_NE(above, levels.begin());
    const double step = *above - *std::prev(above);
    EXPECT_NEAR(step, expected_step, 0.02 * expected_step) << "z " << z;
  }
}

TEST(SensorNoise, DepthStepQuantisationGivesMultiples) {
  const Intrinsics camera = Intrinsics::lmo();
  DepthNoiseModel model = axial_only();
  model.depth_step_mm = 2.0;
  const std::vector<float> clean(static_cast<size_t>(camera.width) * camera.height, 1234.5f);
  const std::vector<float> noisy = apply_depth_noise(clean, cv::Mat(), camera, model, 4);
  std::set<float> levels;
  for (float value : noisy) {
    const double k = value / model.depth_step_mm;
    ASSERT_NEAR(k, std::round(k), 1e-6) << value;
    levels.insert(value);
  }
  EXPECT_GE(levels.size(), 3u);
  const auto above = levels.lower_bound(1234.5f);
  ASSERT_NE(above, levels.begin());
  EXPECT_EQ(*above - *std::prev(above), 2.f);
}

TEST(SensorNoise, LateralNoiseRoughensOnlyEdges) {
  Intrinsics camera = Intrinsics::lmo();
  DepthNoiseModel model = DepthNoiseModel::none();
  model.lateral_sigma_px = 0.7;
  // Left half at 600 mm, right half nothing.
  std::vector<float> clean(static_cast<size_t>(camera.width) * camera.height, 0.f);
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width / 2; ++u)
      clean[static_cast<size_t>(v) * camera.width + u] = 600;
  }
  const std::vector<float> noisy = apply_depth_noise(clean, cv::Mat(), camera, model, 6);
  size_t changed_near = 0, changed_far = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const size_t i = static_cast<size_t>(v) * camera.width + u;
      const bool changed = noisy[i] != clean[i];
      if (std::abs(u - camera.width / 2) <= 2) {
        changed_near += changed;
      } else if (std::abs(u - camera.width / 2) >= 6) {
        changed_far += changed;
      }
    }
  }
  EXPECT_EQ(changed_far, 0u);
  EXPECT_GT(changed_near, static_cast<size_t>(camera.height) / 2);
}

TEST(SensorNoise, DeterministicWhateverTheThreadCount) {
  const Intrinsics camera = Intrinsics::lmo();
  const double tilt = 40 * kPi / 180;
  const std::vector<float> clean =
      plane_depth(camera, Eigen::Vector3d(0, -std::sin(tilt), std::cos(tilt)), 700);
  const DepthNoiseModel model = DepthNoiseModel::structured_light();
  std::vector<float> one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = apply_depth_noise(clean, cv::Mat(), camera, model, 99);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = apply_depth_noise(clean, cv::Mat(), camera, model, 99);
  }
  EXPECT_EQ(one, two);
  EXPECT_NE(one, apply_depth_noise(clean, cv::Mat(), camera, model, 100));
  EXPECT_NE(one, clean);
  // The time-of-flight preset: linear spread, 1 mm steps.
  const DepthNoiseModel tof = DepthNoiseModel::time_of_flight();
  EXPECT_NEAR(tof.sigma_mm(2000) - tof.sigma_mm(1000), tof.axial_sigma1_mm_per_m, 1e-12);
}

TEST(SensorNoise, ColourNoiseBlurAndJpeg) {
  cv::Mat grey(240, 320, CV_8UC3, cv::Scalar(100, 128, 160));
  const cv::Mat noisy = apply_color_noise(grey, 5.0, 0.0, 3);
  cv::Mat diff;
  cv::Mat(noisy).convertTo(diff, CV_64FC3);
  diff -= cv::Scalar(100, 128, 160);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(mean[c], 0.0, 0.1);
    EXPECT_NEAR(sd[c], 5.0, 0.15);  // rounding to integers adds 1/12 to the variance
  }
  EXPECT_EQ(cv::norm(noisy, apply_color_noise(grey, 5.0, 0.0, 3), cv::NORM_INF), 0.0);
  // Shot noise grows with the value: sigma = k sqrt(value).
  const cv::Mat shot = apply_color_noise(grey, 0.0, 1.0, 4);
  cv::Mat shot_diff;
  shot.convertTo(shot_diff, CV_64FC3);
  shot_diff -= cv::Scalar(100, 128, 160);
  cv::meanStdDev(shot_diff, mean, sd);
  EXPECT_NEAR(sd[0], 10.0, 0.3);
  EXPECT_NEAR(sd[2], std::sqrt(160.0), 0.3);
  // Blur smooths the noise; JPEG keeps the size and stays close.
  const cv::Mat blurred = apply_blur(noisy, 1.5);
  cv::Mat blurred_diff;
  blurred.convertTo(blurred_diff, CV_64FC3);
  blurred_diff -= cv::Scalar(100, 128, 160);
  cv::meanStdDev(blurred_diff, mean, sd);
  EXPECT_LT(sd[0], 2.0);
  const cv::Mat jpeg = jpeg_round_trip(noisy, 90);
  ASSERT_EQ(jpeg.size(), noisy.size());
  ASSERT_EQ(jpeg.type(), CV_8UC3);
  EXPECT_LT(cv::norm(jpeg, noisy, cv::NORM_L1) / noisy.total() / 3, 5.0);
  EXPECT_GT(cv::norm(jpeg, noisy, cv::NORM_L1), 0.0);
  ColorEffects effects;
  effects.blur_sigma_px = 1.0;
  effects.noise_sigma = 2.0;
  effects.jpeg_quality = 80;
  const cv::Mat all = apply_color_effects(grey, effects, 1);
  EXPECT_EQ(cv::norm(all, apply_color_effects(grey, effects, 1), cv::NORM_INF), 0.0);
}

// depth_noise_at gives apply_depth_noise's value at any pixel, bit for bit, reading only the
// pixels depth_noise_reads names: checked on a tilted plane with a grazing part, a step, a hole
// and the image border, with every other pixel of the map it reads set to garbage.
TEST(SensorNoise, DepthNoiseAtOnePixelIsTheWholeMapsValueReadingOnlyItsNamedPixels) {
  Intrinsics camera;
  camera.fx = camera.fy = 80;
  camera.cx = 47.5;
  camera.cy = 31.5;
  camera.width = 96;
  camera.height = 64;
  std::vector<float> clean = plane_depth(camera, Eigen::Vector3d(0.0, 0.96, 0.28).normalized(),
                                         150);  // grazing: about 74 degrees
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      float& z = clean[static_cast<size_t>(v) * camera.width + u];
      if (u > 60) z = 700 + 3 * u;                        // a step to a second surface
      if (u >= 20 && u < 26 && v >= 10 && v < 18) z = 0;  // a hole
    }
  }
  for (const DepthNoiseModel& model :
       {DepthNoiseModel::structured_light(), DepthNoiseModel::time_of_flight()}) {
    const std::vector<float> whole = apply_depth_noise(clean, cv::Mat(), camera, model, 77);
    int differs = 0, dropped = 0;
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        std::vector<int> reads;
        depth_noise_reads(camera, model, 77, u, v, reads);
        ASSERT_LE(reads.size(), 5u);
        std::vector<float> sparse(clean.size(), -12345.f);  // never read
        for (const int p : reads) sparse[static_cast<size_t>(p)] = clean[static_cast<size_t>(p)];
        const float value = depth_noise_at(sparse, camera, model, 77, u, v);
        const float expected = whole[static_cast<size_t>(v) * camera.width + u];
        if (std::memcmp(&value, &expected, sizeof value) != 0) ++differs;
        if (expected == 0 && clean[static_cast<size_t>(v) * camera.width + u] > 0) ++dropped;
      }
    }
    EXPECT_EQ(differs, 0);
    EXPECT_GT(dropped, 0) << "the test scene has no grazing dropout";
  }
}

}  // namespace
}  // namespace rdpn
