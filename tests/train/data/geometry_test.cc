// Sample geometry with closed-form answers: K_crop = A K, the xyz map against a direct
// back-projection, the 6D rotation, allocentric <-> egocentric and SITE round trips.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "render/geometry/camera.h"
#include "render/util/random.h"
#include "train/data/crop.h"
#include "train/data/pose_encoding.h"

namespace rdpn::train {
namespace {

CropBox some_box() {
  CropBox box;
  box.centre = {401.3, 187.6};
  box.side = 173.0;
  return box;
}

TEST(Crop, KCropProjectsWhereTheAffineSendsTheProjection) {
  const Intrinsics k = Intrinsics::lmo();
  const Eigen::Matrix3d a = crop_affine(some_box(), 256);
  const Intrinsics k_crop = crop_intrinsics(k, a, 256);
  Rng rng(1, 2);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(rng.uniform(-200, 200), rng.uniform(-200, 200), rng.uniform(300, 2000));
    const Eigen::Vector2d uv = k.project(p);
    const Eigen::Vector3d expected = a * Eigen::Vector3d(uv.x(), uv.y(), 1);
    const Eigen::Vector2d got = k_crop.project(p);
    EXPECT_NEAR(got.x(), expected.x(), 1e-9);
    EXPECT_NEAR(got.y(), expected.y(), 1e-9);
  }
}

TEST(Crop, AffineMapsTheBoxEdgesToTheCropEdges) {
  const CropBox box = some_box();
  const Eigen::Matrix3d a = crop_affine(box, 64);
  // Pixel-centre coordinates: the box's left edge c - s / 2 is the left edge of crop pixel 0
  // (-0.5), its right edge that of pixel 63 (63.5), its centre the crop's centre (31.5).
  const double left = box.centre.x() - box.side / 2;
  EXPECT_NEAR((a * Eigen::Vector3d(left, 0, 1)).x(), -0.5, 1e-12);
  EXPECT_NEAR((a * Eigen::Vector3d(left + box.side, 0, 1)).x(), 63.5, 1e-12);
  EXPECT_NEAR((a * Eigen::Vector3d(box.centre.x(), box.centre.y(), 1)).y(), 31.5, 1e-12);
}

TEST(Crop, XyzMapEqualsDirectBackProjectionOfTheCrop) {
  const Intrinsics k = Intrinsics::lmo();
  // A depth image with a smooth ramp plus an edge.
  cv::Mat depth(k.height, k.width, CV_32F);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) depth.at<float>(v, u) = 700.0f + u + (u > 400 ? 300.0f : 0);
  const CropBox box = some_box();
  const int n = 128;
  const Eigen::Matrix3d a = crop_affine(box, n);
  const cv::Mat crop_depth = warp_nearest(depth, a, n);
  const cv::Mat xyz = back_project_depth(crop_depth, crop_intrinsics(k, a, n));
  const Eigen::Matrix3d inverse = a.inverse();
  for (int v = 0; v < n; v += 7) {
    for (int u = 0; u < n; u += 5) {
      const float d = crop_depth.at<float>(v, u);
      ASSERT_GT(d, 0);
      // Nearest warp: the depth is one of the source pixels, never a blend across the edge.
      EXPECT_EQ(std::fmod(d - 700.0f, 1.0f), 0.0f);
      const Eigen::Vector3d src = inverse * Eigen::Vector3d(u, v, 1);
      const Eigen::Vector3d expected = k.back_project(src.x(), src.y(), d);
      const cv::Vec3f got = xyz.at<cv::Vec3f>(v, u);
      EXPECT_NEAR(got[0], expected.x(), 1e-3);
      EXPECT_NEAR(got[1], expected.y(), 1e-3);
      EXPECT_NEAR(got[2], expected.z(), 1e-3);
    }
  }
}

TEST(Crop, UvMapIsTheNormalisedFullImageCoordinate) {
  const CropBox box = some_box();
  const Eigen::Matrix3d a = crop_affine(box, 64);
  const cv::Mat uv = uv_map(a, 64, 640, 480);
  const Eigen::Vector3d p = a.inverse() * Eigen::Vector3d(10, 20, 1);
  EXPECT_NEAR(uv.at<cv::Vec2f>(20, 10)[0], p.x() / 640, 1e-6);
  EXPECT_NEAR(uv.at<cv::Vec2f>(20, 10)[1], p.y() / 480, 1e-6);
}

TEST(Crop, DynamicZoomInStaysWithinItsRanges) {
  const double bbox[4] = {100, 120, 60, 40};
  ZoomInOptions options;
  const CropBox plain = crop_box_from_bbox(bbox, 640, 480, options, nullptr);
  EXPECT_DOUBLE_EQ(plain.centre.x(), 130);
  EXPECT_DOUBLE_EQ(plain.centre.y(), 140);
  EXPECT_DOUBLE_EQ(plain.side, 90);
  Rng rng(3, 4);
  for (int i = 0; i < 200; ++i) {
    const CropBox box = crop_box_from_bbox(bbox, 640, 480, options, &rng);
    EXPECT_GE(box.side, 90 * 0.75 - 1e-9);
    EXPECT_LE(box.side, 90 * 1.25 + 1e-9);
    EXPECT_LE(std::abs(box.centre.x() - 130), 0.25 * 60 + 1e-9);
    EXPECT_LE(std::abs(box.centre.y() - 140), 0.25 * 40 + 1e-9);
  }
}

// A crop read from a window of the image (at any origin, aligned or not) is the crop of the whole
// image, bit for bit, for both warps and many boxes and sizes: what lets the head phase trace
// only the window its crops read.
TEST(Crop, WarpsOfAWindowAreTheWarpsOfTheWholeImage) {
  cv::Mat image(480, 640, CV_32FC3);
  cv::randu(image, cv::Scalar::all(-1000), cv::Scalar::all(1000));
  Rng rng(3, 0);
  int compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    CropBox box;
    box.centre = Eigen::Vector2d(rng.uniform(-40, 680), rng.uniform(-40, 520));
    box.side = rng.uniform(8, 400);
    const int n = trial % 3 == 0 ? 128 : trial % 3 == 1 ? 32 : 16;
    const Eigen::Matrix3d affine = crop_affine(box, n);
    // The window: what the crop reads, with a margin, clipped to the image.
    const cv::Rect source = crop_source_rect(box) & cv::Rect(0, 0, 640, 480);
    if (source.empty()) continue;
    const int u0 = source.x, v0 = source.y;
    const cv::Mat window = image(source).clone();
    const cv::Point origin(u0, v0);
    for (const bool nearest : {true, false}) {
      const cv::Mat whole =
          nearest ? warp_nearest(image, affine, n) : warp_bilinear(image, affine, n);
      const cv::Mat part = nearest ? warp_nearest(window, affine, n, origin)
                                   : warp_bilinear(window, affine, n, origin);
      ASSERT_EQ(cv::norm(whole, part, cv::NORM_INF), 0.0)
          << (nearest ? "nearest" : "bilinear") << ", trial " << trial << ", origin (" << u0 << ", "
          << v0 << "), n " << n;
    }
    ++compared;
  }
  EXPECT_GT(compared, 150);
}

TEST(PoseEncoding, SixDRoundTrip) {
  Rng rng(5, 6);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Matrix3d r = rng.rotation();
    EXPECT_LT((rotation_from_6d(rotation_to_6d(r)) - r).cwiseAbs().maxCoeff(), 1e-12);
  }
  // The torch version agrees with the Eigen one on non-orthonormal input.
  Eigen::Matrix<double, 6, 1> raw;
  raw << 1.0, 0.2, -0.3, 0.1, 0.9, 0.4;
  const Eigen::Matrix3d expected = rotation_from_6d(raw);
  const auto t = rotation_from_6d(torch::tensor({1.0, 0.2, -0.3, 0.1, 0.9, 0.4}).view({1, 6}));
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(t[0][a][b].item<double>(), expected(a, b), 1e-6);
}

TEST(PoseEncoding, AllocentricEgocentricRoundTrip) {
  Rng rng(7, 8);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Matrix3d r = rng.rotation();
    const Eigen::Vector3d t(rng.uniform(-300, 300), rng.uniform(-300, 300), rng.uniform(400, 1500));
    const Eigen::Matrix3d allo = allocentric_from_egocentric(r, t);
    EXPECT_LT((egocentric_from_allocentric(allo, t) - r).cwiseAbs().maxCoeff(), 1e-12);
    // The view rotation takes the optical axis to the object's ray; torch agrees with Eigen.
    const Eigen::Matrix3d view = view_rotation(t);
    EXPECT_LT((view * Eigen::Vector3d::UnitZ() - t.normalized()).norm(), 1e-12);
    const auto tv =
        view_rotation(torch::tensor({t.x(), t.y(), t.z()}, torch::kFloat64).view({1, 3}));
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(tv[0][a][b].item<double>(), view(a, b), 1e-12);
  }
  // An object on the optical axis: allocentric = egocentric.
  const Eigen::Matrix3d r = rng.rotation();
  EXPECT_LT((allocentric_from_egocentric(r, {0, 0, 800}) - r).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PoseEncoding, SiteRoundTrip) {
  const Intrinsics k = Intrinsics::lmo();
  const CropBox box = some_box();
  const Eigen::Vector3d t(83.0, -41.0, 912.0);
  const Eigen::Vector3d site = site_encode(t, k, box, 256);
  EXPECT_LT((site_decode(site, k, box, 256) - t).norm(), 1e-9);
  // Relative depth: t_z (m) over the zoom n / side.
  EXPECT_NEAR(site.z(), 0.912 / (256 / box.side), 1e-12);
  const auto kt = torch::from_blob(const_cast<double*>(Eigen::Matrix3d(k.K().transpose()).data()),
                                   {1, 3, 3}, torch::kFloat64)
                      .clone();
  const auto decoded = site_decode(
      torch::tensor({site.x(), site.y(), site.z()}, torch::kFloat64).view({1, 3}), kt,
      torch::tensor({box.centre.x(), box.centre.y(), box.side}, torch::kFloat64).view({1, 3}), 256);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(decoded[0][c].item<double>(), t[c], 1e-9);
}

}  // namespace
}  // namespace rdpn::train
