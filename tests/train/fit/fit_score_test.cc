// The ICP score of the depth fit (train/fit/fit_score.h) on a scene with a known answer: a box
// whose two halves have different colours, seen at its true pose and turned 180 degrees about
// its long axis's normal, which puts the same surface on the same depth but the colours the
// other way round.
#include "train/fit/fit_score.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "render/util/random.h"

namespace rdpn::train {
namespace {

// Points on the surface of a box 120 x 60 x 30 mm (object frame) and their colours: green where
// x > 0, dark grey where x < 0.
struct ColouredBox {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3f> rgb;
};

Eigen::Vector3f box_colour(const Eigen::Vector3d& p) {
  return p.x() > 0 ? Eigen::Vector3f(0.1f, 0.7f, 0.4f) : Eigen::Vector3f(0.15f, 0.15f, 0.15f);
}

ColouredBox coloured_box(int n, uint64_t seed) {
  Rng rng(seed, 0);
  const Eigen::Vector3d half(60, 30, 15);
  ColouredBox box;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p;
    for (int c = 0; c < 3; ++c) p[c] = rng.uniform(-half[c], half[c]);
    const int axis = rng.uniform_int(0, 2);
    p[axis] = rng.uniform() < 0.5 ? -half[axis] : half[axis];
    box.points.push_back(p);
    box.rgb.push_back(box_colour(p));
  }
  return box;
}

Pose true_pose() {
  Pose pose;
  pose.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 0.9, -0.3).normalized()).toRotationMatrix();
  pose.t_mm = {20, -15, 700};
  return pose;
}

// A third of the points in the camera as a sensor sees them: colours times a light (per channel:
// a slightly tinted light).
ObservedPoints observe(const ColouredBox& box, const Pose& pose, const Eigen::Vector3f& gain) {
  ObservedPoints seen;
  for (size_t i = 0; i < box.points.size(); i += 3) {
    seen.cam_mm.push_back(pose.apply(box.points[i]));
    seen.rgb.push_back(box.rgb[i].cwiseProduct(gain));
  }
  return seen;
}

TEST(ExplainedShare, ColourTellsAFlipThatDepthCannot) {
  const ColouredBox box = coloured_box(6000, 3);
  const metrics::ModelPoints points(box.points);
  const ScoredModel model{&points, &box.rgb};
  const Pose gt = true_pose();
  Pose flipped = gt;  // the box turned 180 deg about its z axis: the same surface, x -> -x
  flipped.R = gt.R * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const ObservedPoints seen = observe(box, gt, {0.62f, 0.66f, 0.6f});

  const ExplainOptions depth_only{6.0, 0.0};
  EXPECT_DOUBLE_EQ(explained_share(model, seen, gt, depth_only), 1.0);
  EXPECT_DOUBLE_EQ(explained_share(model, seen, flipped, depth_only), 1.0);

  const ExplainOptions with_colour{6.0, 0.1};
  EXPECT_DOUBLE_EQ(explained_share(model, seen, gt, with_colour), 1.0);  // the gain is fitted
  EXPECT_LT(explained_share(model, seen, flipped, with_colour), 0.1);
}

TEST(ExplainedShare, CountsOnlyPointsOnTheModelAndNoneWithoutPoints) {
  const ColouredBox box = coloured_box(6000, 4);
  const metrics::ModelPoints points(box.points);
  const ScoredModel model{&points, &box.rgb};
  const Pose gt = true_pose();
  ObservedPoints seen = observe(box, gt, {1, 1, 1});
  const size_t on_model = seen.size();
  for (size_t i = 0; i < on_model / 3; ++i) {  // a quarter of the points 50 mm off the surface
    seen.cam_mm.push_back(gt.apply(Eigen::Vector3d(0, 0, 65 + 0.01 * i)));
    seen.rgb.push_back({0.1f, 0.7f, 0.4f});
  }
  const double expected = static_cast<double>(on_model) / seen.size();
  EXPECT_DOUBLE_EQ(explained_share(model, seen, gt, {6.0, 0.0}), expected);
  EXPECT_DOUBLE_EQ(explained_share(model, seen, gt, {6.0, 0.1}), expected);
  // A model without colours, or points without colours, fall back to the depth test.
  const ScoredModel plain{&points, nullptr};
  ObservedPoints grey = seen;
  grey.rgb.clear();
  EXPECT_DOUBLE_EQ(explained_share(plain, seen, gt, {6.0, 0.1}), expected);
  EXPECT_DOUBLE_EQ(explained_share(model, grey, gt, {6.0, 0.1}), expected);
  EXPECT_EQ(explained_share(model, ObservedPoints{}, gt, {6.0, 0.1}), 0.0);
  EXPECT_EQ(seen.every(4).size(), (seen.size() + 3) / 4);
  EXPECT_EQ(seen.every(4).rgb.size(), seen.every(4).size());
}

}  // namespace
}  // namespace rdpn::train
