// Rigid fits with known answers (train/fit/rigid_fit.h): exact recovery from clean pairs, the
// degenerate cases, RANSAC under 40 % wrong pairs, distinct hypotheses, and ICP's convergence.
#include "train/fit/rigid_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "render/util/random.h"
#include "tests/train/test_surfaces.h"
#include "train/metrics/pose_error.h"

namespace rdpn::train {
namespace {

Pose some_pose() {
  Pose pose;
  pose.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  pose.t_mm = {35.0, -20.0, 820.0};
  return pose;
}

// Points of an asymmetric cloud (object frame, mm): a box 120 x 60 x 30 with a bump.
std::vector<Eigen::Vector3d> asymmetric_cloud(int n, uint64_t seed) {
  Rng rng(seed, 0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p(rng.uniform(-60, 60), rng.uniform(-30, 30), rng.uniform(-15, 15));
    if (p.x() > 30) p.z() += 25;  // the bump: no symmetry left
    points.push_back(p);
  }
  return points;
}

double angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return metrics::rotation_error_deg(a, b);
}

TEST(FitRigid, RecoversThePoseFromCleanPairs) {
  const Pose gt = some_pose();
  PointPairs pairs;
  for (const Eigen::Vector3d& p : asymmetric_cloud(50, 1)) pairs.add(p, gt.apply(p));
  const std::optional<Pose> fit = fit_rigid(pairs);
  ASSERT_TRUE(fit);
  EXPECT_LT(angle_deg(fit->R, gt.R), 1e-6);
  EXPECT_LT((fit->t_mm - gt.t_mm).norm(), 1e-6);
  EXPECT_NEAR(fit->R.determinant(), 1.0, 1e-12);
  // A subset of 3 gives the same pose.
  const std::optional<Pose> three = fit_rigid(pairs, {4, 17, 33});
  ASSERT_TRUE(three);
  EXPECT_LT(angle_deg(three->R, gt.R), 1e-6);
}

TEST(FitRigid, NothingFromTooFewOrCollinearPairs) {
  const Pose gt = some_pose();
  PointPairs two, line;
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d p(1.0 * i, 2.0 * i, 0);
    two.add(p, gt.apply(p));
  }
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d p(10.0 * i, 5.0 * i, -3.0 * i);
    line.add(p, gt.apply(p));
  }
  EXPECT_FALSE(fit_rigid(two));
  EXPECT_FALSE(fit_rigid(line));
}

TEST(FitRigidRansac, FindsThePoseAmongFortyPercentWrongPairs) {
  const Pose gt = some_pose();
  Rng rng(3, 0);
  PointPairs pairs;
  int good = 0;
  for (const Eigen::Vector3d& p : asymmetric_cloud(200, 2)) {
    if (rng.uniform() < 0.4) {
      pairs.add(p, gt.apply(p) + 80.0 * rng.unit_vector());  // wrong by 80 mm
    } else {
      pairs.add(p, gt.apply(p) + Eigen::Vector3d(rng.uniform(-1, 1), 0, 0));  // 1 mm noise
      ++good;
    }
  }
  RansacOptions options;
  options.inlier_mm = 10;
  options.hypotheses = 4;
  const std::vector<RansacFit> fits = fit_rigid_ransac(pairs, options);
  ASSERT_FALSE(fits.empty());
  EXPECT_EQ(fits[0].inliers, good);
  EXPECT_LT(angle_deg(fits[0].cam_from_obj.R, gt.R), 0.5);
  EXPECT_LT((fits[0].cam_from_obj.t_mm - gt.t_mm).norm(), 1.0);
  for (size_t i = 1; i < fits.size(); ++i) {
    EXPECT_LE(fits[i].inliers, fits[0].inliers);
    for (size_t j = 0; j < i; ++j)
      EXPECT_GT(angle_deg(fits[i].cam_from_obj.R, fits[j].cam_from_obj.R), options.distinct_deg);
  }
  // The same seed gives the same hypotheses.
  const std::vector<RansacFit> again = fit_rigid_ransac(pairs, options);
  ASSERT_EQ(again.size(), fits.size());
  for (size_t i = 0; i < fits.size(); ++i) {
    EXPECT_EQ(again[i].cam_from_obj.R, fits[i].cam_from_obj.R);
    EXPECT_EQ(again[i].cam_from_obj.t_mm, fits[i].cam_from_obj.t_mm);
  }
  EXPECT_TRUE(fit_rigid_ransac(PointPairs{}, options).empty());
}

TEST(RefineIcp, ConvergesFromTwelveDegreesAndFifteenMillimetres) {
  const Pose gt = some_pose();
  const metrics::ModelPoints model(two_box_surface(4000, 4));
  // The observed points: the model points of one side (z > 0), as a camera would see them.
  std::vector<Eigen::Vector3d> observed;
  for (const Eigen::Vector3d& p : model.points())
    if (p.z() > 0) observed.push_back(gt.apply(p));
  Pose start = gt;
  start.R = Eigen::AngleAxisd(12.0 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized()) * gt.R;
  start.t_mm += Eigen::Vector3d(10, -8, 8);
  IcpOptions options;
  options.iterations = 40;
  const Pose r = refine_icp(model, observed, start, options);
  EXPECT_LT(angle_deg(r.R, gt.R), 0.05);
  EXPECT_LT((r.t_mm - gt.t_mm).norm(), 0.05);
  // No observed points: the start comes back.
  const Pose none = refine_icp(model, {}, start, options);
  EXPECT_EQ(none.R, start.R);
  EXPECT_EQ(none.t_mm, start.t_mm);
}

}  // namespace
}  // namespace rdpn::train
