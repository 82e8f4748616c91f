// Losses on small hand-made tensors with known values; the symmetric point-matching loss is zero
// for a pose rotated by a symmetry.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "render/models/object_db.h"
#include "train/data/object_table.h"
#include "train/training/losses.h"

namespace rdpn::train {
namespace {

torch::Tensor matrix(const Eigen::Matrix3d& m) {
  auto t = torch::empty({3, 3});
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t[i][j] = m(i, j);
  return t;
}

TEST(Losses, MaskL1) {
  const auto mask = torch::tensor({1.0f, 0.0f, 1.0f, 1.0f}).view({1, 1, 2, 2});
  NetOutput out;
  out.mask_out = torch::zeros({1, 1, 2, 2});  // sigmoid = 0.5 everywhere
  set_mask_maps(false, &out);
  EXPECT_NEAR(mask_l1_loss(out.mask, mask).item<double>(), 0.5, 1e-7);
  out.mask_out = torch::tensor({20.0f, -20.0f, 20.0f, 20.0f}).view({1, 1, 2, 2});
  set_mask_maps(false, &out);
  EXPECT_NEAR(mask_l1_loss(out.mask, mask).item<double>(), 0.0, 1e-7);
  // model.mask_output raw: the raw channel itself, |0.5 - 1| + |0.5 - 0| + 2 |1 - 1| over 4.
  out.mask_out = torch::tensor({0.5f, 0.5f, 1.0f, 1.0f}).view({1, 1, 2, 2});
  set_mask_maps(true, &out);
  EXPECT_NEAR(mask_l1_loss(out.mask, mask).item<double>(), 0.25, 1e-7);
}

TEST(Losses, RegionCrossEntropyCountsVisiblePixelsOnly) {
  // 3 classes, uniform logits: ln 3 per pixel. A confident right answer at the one visible pixel
  // with a wrong, confident answer at an invisible pixel gives ~0.
  auto logit = torch::zeros({1, 3, 1, 2});
  const auto region = torch::tensor({2, 1}, torch::kInt64).view({1, 1, 2});
  const auto mask = torch::tensor({1.0f, 0.0f}).view({1, 1, 1, 2});
  EXPECT_NEAR(region_ce_loss(logit, region, mask).item<double>(), std::log(3.0), 1e-6);
  logit[0][2][0][0] = 30.0f;  // right at the visible pixel
  logit[0][0][0][1] = 30.0f;  // wrong at the invisible one
  EXPECT_NEAR(region_ce_loss(logit, region, mask).item<double>(), 0.0, 1e-6);
}

TEST(Losses, ResidualL1OnVisiblePixels) {
  const auto pred = torch::zeros({1, 3, 1, 2});
  auto target = torch::zeros({1, 3, 1, 2});
  target[0][0][0][0] = 0.3f;
  target[0][2][0][0] = -0.1f;
  target[0][1][0][1] = 5.0f;  // invisible: ignored
  const auto mask = torch::tensor({1.0f, 0.0f}).view({1, 1, 1, 2});
  EXPECT_NEAR(masked_l1_loss(pred, target, mask).item<double>(), 0.4, 1e-6);
}

TEST(Losses, PointMatchingKnownValue) {
  // One point (1, 0, 0); a rotation of 90 degrees about z moves it to (0, 1, 0): mean L1 over
  // the 3 axes = (1 + 1 + 0) / 3.
  const auto points = torch::tensor({1.0f, 0.0f, 0.0f}).view({1, 1, 3});
  const auto identity = torch::eye(3).view({1, 3, 3});
  const auto rz = matrix(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix())
                      .view({1, 3, 3});
  const auto no_symmetry = torch::eye(3).view({1, 1, 3, 3});
  EXPECT_NEAR(symmetric_pm_loss(rz, identity, points, no_symmetry).item<double>(), 2.0 / 3.0, 1e-6);
}

TEST(Losses, SymmetricPointMatchingIsZeroForASymmetricPose) {
  ModelInfo info;
  read_symmetries_json(
      {{"symmetries_discrete", nlohmann::json::array({{-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0,
                                                       0, 1}})}},  // 180 degrees about z
      "test", info.symmetries);
  const auto discrete = symmetry_rotations(info, 36);
  ASSERT_EQ(discrete.size(), 2u);
  const auto points = torch::randn({1, 50, 3});
  const Eigen::Matrix3d r_gt =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const auto syms = torch::stack({matrix(discrete[0]), matrix(discrete[1])}).unsqueeze(0);
  const auto gt = matrix(r_gt).unsqueeze(0);
  const auto pred = matrix(r_gt * discrete[1]).unsqueeze(0);
  EXPECT_NEAR(symmetric_pm_loss(pred, gt, points, syms).item<double>(), 0.0, 1e-6);
  // Without the symmetry the same prediction is far off.
  EXPECT_GT(symmetric_pm_loss(pred, gt, points, syms.slice(1, 0, 1)).item<double>(), 0.1);

  // A continuous symmetry about y: any multiple of 10 degrees gives zero.
  ModelInfo cylinder;
  cylinder.symmetries.continuous = {{Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero()}};
  const auto continuous = symmetry_rotations(cylinder, 36);
  ASSERT_EQ(continuous.size(), 36u);
  std::vector<torch::Tensor> rows;
  for (const auto& r : continuous) rows.push_back(matrix(r));
  const auto csyms = torch::stack(rows).unsqueeze(0);
  const auto cpred =
      matrix(r_gt *
             Eigen::AngleAxisd(13 * 2 * M_PI / 36, Eigen::Vector3d::UnitY()).toRotationMatrix())
          .unsqueeze(0);
  EXPECT_NEAR(symmetric_pm_loss(cpred, gt, points, csyms).item<double>(), 0.0, 1e-6);
}

TEST(Losses, GradientFlowsToThePrediction) {
  const auto points = torch::randn({2, 20, 3});
  auto pred = torch::randn({2, 3, 3}).requires_grad_(true);
  const auto gt = torch::eye(3).repeat({2, 1, 1});
  const auto syms = torch::eye(3).repeat({2, 4, 1, 1});
  symmetric_pm_loss(pred, gt, points, syms).backward();
  ASSERT_TRUE(pred.grad().defined());
  EXPECT_GT(pred.grad().abs().sum().item<double>(), 0);
}

}  // namespace
}  // namespace rdpn::train
