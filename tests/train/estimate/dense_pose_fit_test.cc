// The depth fit's ICP stage (train/estimate/dense_pose_fit.h) on a scene with a known answer: an
// asymmetric object seen by a pinhole camera, the network's only guess (the pose head's) turned
// 180 degrees. ICP from that guess stays in its wrong basin; the starts spread over SO(3) and
// the score over the observed depth find the true pose.
#include "train/estimate/dense_pose_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "tests/train/test_surfaces.h"
#include "train/metrics/pose_error.h"

namespace rdpn::train {
namespace {

// The camera points a depth sensor at `size` x `size` (focal `f`, centred) sees of the points
// at `pose`: the nearest point per pixel (a z-buffer), zeros elsewhere.
cv::Mat observe(const std::vector<Eigen::Vector3d>& points, const Pose& pose, int size, double f) {
  cv::Mat xyz(size, size, CV_32FC3, cv::Scalar(0, 0, 0));
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d c = pose.apply(p);
    const int u = static_cast<int>(std::lround(f * c.x() / c.z() + (size - 1) / 2.0));
    const int v = static_cast<int>(std::lround(f * c.y() / c.z() + (size - 1) / 2.0));
    if (u < 0 || v < 0 || u >= size || v >= size) continue;
    cv::Vec3f& seen = xyz.at<cv::Vec3f>(v, u);
    if (seen[2] == 0 || c.z() < seen[2]) seen = cv::Vec3f(c.x(), c.y(), c.z());
  }
  return xyz;
}

// The asymmetric two-box object at a known pose, seen at 2m x 2m by a centred camera (focal 250
// px), a mask of 1 everywhere, and the pose head's guess turned 180 deg about the object's x
// axis (the block ends up underneath). The ICP alone of every test; no dense coordinates.
struct FlippedHeadScene {
  static constexpr int m = 32;
  static constexpr double kFocal = 250.0;
  std::vector<Eigen::Vector3d> surface = two_box_surface(40000, 5);
  metrics::ModelPoints model{surface};
  Pose gt, head;
  CropObservation observation;
  CropPrediction prediction;
  FitModel fit_model;
  DenseFitOptions options;

  FlippedHeadScene() {
    gt.R = Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.3, 0.8, -0.2).normalized()).toRotationMatrix();
    gt.t_mm = {10, -5, 600};
    head = gt;
    head.R = gt.R * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    observation.cam_xyz_2m = observe(surface, gt, 2 * m, kFocal);
    prediction.mask_prob = cv::Mat(m, m, CV_32F, cv::Scalar(1));
    prediction.obj_xyz_mm = cv::Mat(m, m, CV_32FC3, cv::Scalar(0, 0, 0));
    fit_model.points = &model;
    fit_model.diameter_mm = 150;
    options.source = PoseSource::kHead;
    options.icp = true;
  }
  Pose fit() const { return dense_pose(head, prediction, observation, fit_model, options); }
};

TEST(DensePose, SpreadStartsRecoverAPoseTheHeadMissedBy180Degrees) {
  FlippedHeadScene scene;
  scene.options.spread_starts = 0;
  EXPECT_GT(metrics::rotation_error_deg(scene.fit().R, scene.gt.R), 90.0);

  scene.options.spread_starts = 64;
  const Pose spread = scene.fit();
  EXPECT_LT(metrics::rotation_error_deg(spread.R, scene.gt.R), 2.0);
  EXPECT_LT((spread.t_mm - scene.gt.t_mm).norm(), 2.0);
  // Deterministic: the same pose again.
  const Pose again = scene.fit();
  EXPECT_EQ(again.R, spread.R);
  EXPECT_EQ(again.t_mm, spread.t_mm);
}

TEST(DensePose, MaskThresholdFollowsTheCropsHighestProbabilityWhenItIsLow) {
  cv::Mat mask(4, 4, CV_32F, cv::Scalar(0.1));
  mask.at<float>(1, 2) = 0.3f;
  DenseFitOptions options;
  EXPECT_DOUBLE_EQ(object_mask_threshold(mask, options), 0.5 * 0.3f);
  mask.at<float>(1, 2) = 0.9f;
  EXPECT_DOUBLE_EQ(object_mask_threshold(mask, options), 0.5 * 0.9f);
  mask.at<float>(1, 2) = 1.0f;
  EXPECT_DOUBLE_EQ(object_mask_threshold(mask, options), 0.5);
  options.mask_relative = 0;  // the fixed threshold only
  mask.at<float>(1, 2) = 0.3f;
  EXPECT_DOUBLE_EQ(object_mask_threshold(mask, options), 0.5);
}

// A network unsure everywhere (object pixels at 0.3, the wall behind at 0.05): with the fixed
// threshold no depth point is the object's and the head's flipped guess stays; with the relative
// threshold the object's points (0.3 > 0.5 x 0.3; the wall's 0.05 is not) give the pose.
TEST(DensePose, RelativeMaskThresholdFitsAnUnsureMask) {
  FlippedHeadScene scene;
  const int m = FlippedHeadScene::m;
  scene.prediction.mask_prob.setTo(0.05);
  int object_pixels = 0;
  for (int v = 0; v < 2 * m; ++v)
    for (int u = 0; u < 2 * m; ++u) {
      cv::Vec3f& cam = scene.observation.cam_xyz_2m.at<cv::Vec3f>(v, u);
      if (cam[2] > 0) {
        scene.prediction.mask_prob.at<float>(v / 2, u / 2) = 0.3f;
        ++object_pixels;
      } else {  // a wall 900 mm away
        const float z = 900, f = FlippedHeadScene::kFocal;
        cam = cv::Vec3f((u - (2 * m - 1) / 2.f) * z / f, (v - (2 * m - 1) / 2.f) * z / f, z);
      }
    }
  ASSERT_GT(object_pixels, 100);

  scene.options.mask_relative = 0;
  const Pose fixed = scene.fit();
  EXPECT_EQ(fixed.R, scene.head.R);
  EXPECT_EQ(fixed.t_mm, scene.head.t_mm);

  scene.options.mask_relative = 0.5;
  const Pose relative = scene.fit();
  EXPECT_LT(metrics::rotation_error_deg(relative.R, scene.gt.R), 2.0);
  EXPECT_LT((relative.t_mm - scene.gt.t_mm).norm(), 2.0);
}

// The official code's pose (--pose lsf): one least-squares fit over the mask > 0.5. Exact
// correspondences give the pose; pixels under 0.5 are left out (their coordinates are wrong here,
// and the pose stays exact); a fifth of the masked pixels wrong moves the least-squares pose where
// the RANSAC fit keeps it; no pixel over 0.5 leaves the head's pose.
TEST(DensePose, LeastSquaresFitIsExactOnExactPairsAndMovedByOutliersRansacIgnores) {
  constexpr int m = 32;
  Pose gt, head;
  gt.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(-0.2, 0.5, 0.8).normalized()).toRotationMatrix();
  gt.t_mm = {-20, 15, 700};
  head.t_mm = {0, 0, 900};
  const std::vector<Eigen::Vector3d> surface = two_box_surface(m * m, 11);
  CropPrediction prediction;
  prediction.mask_prob = cv::Mat(m, m, CV_32F, cv::Scalar(0.9));
  prediction.obj_xyz_mm = cv::Mat(m, m, CV_32FC3);
  CropObservation observation;
  observation.cam_xyz_m = cv::Mat(m, m, CV_32FC3);
  for (int i = 0; i < m * m; ++i) {
    const Eigen::Vector3d cam = gt.apply(surface[i]);
    prediction.obj_xyz_mm.at<cv::Vec3f>(i / m, i % m) =
        cv::Vec3f(float(surface[i].x()), float(surface[i].y()), float(surface[i].z()));
    observation.cam_xyz_m.at<cv::Vec3f>(i / m, i % m) =
        cv::Vec3f(float(cam.x()), float(cam.y()), float(cam.z()));
  }
  FitModel model;
  model.diameter_mm = 150;
  DenseFitOptions options;
  options.source = PoseSource::kLeastSquares;
  const auto errors = [&](const Pose& p) {
    return std::make_pair(metrics::rotation_error_deg(p.R, gt.R), (p.t_mm - gt.t_mm).norm());
  };
  const auto [re_exact, te_exact] =
      errors(dense_pose(head, prediction, observation, model, options));
  EXPECT_LT(re_exact, 0.01);
  EXPECT_LT(te_exact, 0.01);

  // Every fifth pixel's coordinates 80 mm off: under the mask threshold they change nothing ...
  for (int i = 0; i < m * m; i += 5) {
    prediction.obj_xyz_mm.at<cv::Vec3f>(i / m, i % m) += cv::Vec3f(80, -60, 40);
    prediction.mask_prob.at<float>(i / m, i % m) = 0.4f;
  }
  EXPECT_LT(errors(dense_pose(head, prediction, observation, model, options)).second, 0.01);
  // ... over it they move the least-squares pose, and RANSAC still finds the true one.
  for (int i = 0; i < m * m; i += 5) prediction.mask_prob.at<float>(i / m, i % m) = 0.6f;
  EXPECT_GT(errors(dense_pose(head, prediction, observation, model, options)).second, 5.0);
  options.source = PoseSource::kFit;
  EXPECT_LT(errors(dense_pose(head, prediction, observation, model, options)).second, 1.0);

  // No pixel over 0.5: the head's pose.
  options.source = PoseSource::kLeastSquares;
  prediction.mask_prob.setTo(0.3);
  const Pose fallback = dense_pose(head, prediction, observation, model, options);
  EXPECT_EQ(fallback.t_mm, head.t_mm);
  EXPECT_EQ(to_string(parse_pose_source("lsf", "test")), "lsf");
}

}  // namespace
}  // namespace rdpn::train
