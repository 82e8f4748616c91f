#pragma once
// A trivial pose estimator that gives the accuracy figures a floor (issue 7): for each box,
//   t = the box centre back-projected at the median measured depth inside the box (mm);
//   R = the mean allocentric rotation of the object over the training splits' ground truth
//       (the chordal L2 mean: the sum of the matrices projected onto SO(3) by SVD), turned
//       egocentric at t (pose_encoding.h).
// It needs nothing but the training splits' scene_gt.json files.
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "train/estimate/pose_estimator.h"

namespace rdpn::train {

class BaselineEstimator : public PoseEstimator {
 public:
  /// Reads scene_gt.json of every scene of `training_splits` (DATASET/SPLIT folders); only
  /// `obj_ids` when given. Throws rdpn::Error naming the folder when a split has no scenes.
  BaselineEstimator(const std::vector<std::string>& training_splits, std::vector<int> obj_ids);

  std::vector<PoseResult> estimate(const RgbdImage& image,
                                   const std::vector<PoseRequest>& requests) override;
  const std::vector<int>& obj_ids() const override { return obj_ids_; }
  std::string name() const override { return "baseline"; }

  /// The mean allocentric rotation of an object (for tests).
  const Eigen::Matrix3d& mean_allocentric(int obj_id) const;

 private:
  std::vector<int> obj_ids_;
  std::map<int, Eigen::Matrix3d> mean_allo_;
};

/// Median of the valid (> 0) depths of the pixels whose centres lie inside the box (x, y, w, h),
/// mm; 0 when there is none.
double median_depth_in_box(const cv::Mat& depth_mm, const std::array<double, 4>& bbox_xywh);

/// The rotation nearest (Frobenius) to a 3x3 matrix: U V^T of its SVD, with the sign fixed so
/// that det = +1.
Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& m);

}  // namespace rdpn::train
