#include "train/estimate/baseline_estimator.h"

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>

#include "render/io/bop_io.h"
#include "render/util/error.h"
#include "train/data/pose_encoding.h"

namespace rdpn::train {
namespace fs = std::filesystem;

Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double median_depth_in_box(const cv::Mat& depth_mm, const std::array<double, 4>& bbox_xywh) {
  const int u0 = std::max(0, static_cast<int>(std::ceil(bbox_xywh[0])));
  const int v0 = std::max(0, static_cast<int>(std::ceil(bbox_xywh[1])));
  const int u1 =
      std::min(depth_mm.cols - 1, static_cast<int>(std::floor(bbox_xywh[0] + bbox_xywh[2])));
  const int v1 =
      std::min(depth_mm.rows - 1, static_cast<int>(std::floor(bbox_xywh[1] + bbox_xywh[3])));
  std::vector<float> values;
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      const float d = depth_mm.at<float>(v, u);
      if (d > 0) values.push_back(d);
    }
  if (values.empty()) return 0;
  auto mid = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

BaselineEstimator::BaselineEstimator(const std::vector<std::string>& training_splits,
                                     std::vector<int> obj_ids) {
  const std::set<int> wanted(obj_ids.begin(), obj_ids.end());
  std::map<int, Eigen::Matrix3d> sums;
  for (const std::string& split : training_splits) {
    const std::vector<int> scenes = list_scene_ids(split);
    if (scenes.empty()) throw_input_error(split, "", "scene folders {scene_id:06d}", "none");
    for (const int scene_id : scenes) {
      ScenePaths paths;
      paths.dir = fs::path(split) / zero_padded6(scene_id);
      for (const auto& [im_id, instances] : read_scene_gt(paths.scene_gt())) {
        (void)im_id;
        for (const GtInstance& gt : instances) {
          if (!wanted.empty() && !wanted.count(gt.obj_id)) continue;
          auto [it, inserted] = sums.try_emplace(gt.obj_id, Eigen::Matrix3d::Zero());
          (void)inserted;
          it->second += allocentric_from_egocentric(gt.cam_from_obj.R, gt.cam_from_obj.t_mm);
        }
      }
    }
  }
  for (const auto& [obj_id, sum] : sums) {
    obj_ids_.push_back(obj_id);
    mean_allo_[obj_id] = project_to_rotation(sum);
  }
  if (obj_ids_.empty())
    throw_input_error(training_splits.empty() ? "" : training_splits[0], "scene_gt.json",
                      "ground truth of the objects to estimate", "none");
}

const Eigen::Matrix3d& BaselineEstimator::mean_allocentric(int obj_id) const {
  const auto it = mean_allo_.find(obj_id);
  if (it == mean_allo_.end())
    throw_input_error("", "obj_id", "an object of the training splits", std::to_string(obj_id));
  return it->second;
}

std::vector<PoseResult> BaselineEstimator::estimate(const RgbdImage& image,
                                                    const std::vector<PoseRequest>& requests) {
  std::vector<PoseResult> results;
  for (const PoseRequest& request : requests) {
    const auto start = std::chrono::steady_clock::now();
    PoseResult r;
    r.obj_id = request.obj_id;
    r.score = request.score;
    const auto& b = request.bbox_xywh;
    double z = median_depth_in_box(image.depth_mm, b);
    if (z <= 0) z = 1000;  // no depth in the box: a fixed guess of 1 m
    const Eigen::Vector3d centre(b[0] + 0.5 * b[2], b[1] + 0.5 * b[3], 1.0);
    r.cam_from_obj.t_mm = z * (image.k.K().inverse() * centre);
    r.cam_from_obj.R =
        egocentric_from_allocentric(mean_allocentric(request.obj_id), r.cam_from_obj.t_mm);
    r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    results.push_back(r);
  }
  return results;
}

}  // namespace rdpn::train
