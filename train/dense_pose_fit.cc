#include "train/dense_pose_fit.h"

#include <algorithm>
#include <cstring>

#include "render/error.h"

namespace rdpn::train {

PoseSource parse_pose_source(const std::string& text, const std::string& where) {
  if (text == "head") return PoseSource::kHead;
  if (text == "fit") return PoseSource::kFit;
  throw_input_error(where, "pose source", "head or fit", text);
}

std::string to_string(PoseSource source) {
  return source == PoseSource::kFit ? "fit" : "head";
}

CropPrediction decode_crop(const NetOutput& out, int64_t b, const ObjectTable& table, int64_t row) {
  const torch::Tensor mask = torch::sigmoid(out.mask_logit[b][0]).to(torch::kCPU).contiguous();
  torch::Tensor xyz = out.coordinates[b].to(torch::kCPU);  // [3, m, m], normalised
  if (out.region_logit.defined()) {
    // Anchor of the most probable class 1..K (background excluded), as the pose head sees it.
    const torch::Tensor index = out.region_logit[b].slice(0, 1).argmax(0).to(torch::kCPU);
    const torch::Tensor anchors = table.anchors_norm[row];  // [K, 3]
    xyz = xyz + anchors.index_select(0, index.flatten()).t().reshape(xyz.sizes());
  }
  const ObjectEntry& entry = table.entries[static_cast<size_t>(row)];
  const int m = static_cast<int>(mask.size(0));
  CropPrediction p;
  p.mask_prob = cv::Mat(m, m, CV_32F);
  std::memcpy(p.mask_prob.data, mask.data_ptr<float>(), sizeof(float) * m * m);
  p.obj_xyz_mm = cv::Mat(m, m, CV_32FC3);
  xyz = xyz.contiguous();
  const auto a = xyz.accessor<float, 3>();
  for (int v = 0; v < m; ++v)
    for (int u = 0; u < m; ++u) {
      cv::Vec3f& x = p.obj_xyz_mm.at<cv::Vec3f>(v, u);
      for (int c = 0; c < 3; ++c)
        x[c] = static_cast<float>(entry.centre_mm[c] + entry.scale_mm[c] * a[c][v][u]);
    }
  return p;
}

cv::Mat crop_camera_xyz(const cv::Mat& depth_mm, const Intrinsics& k, const CropBox& box,
                        int size) {
  const Eigen::Matrix3d affine = crop_affine(box, size);
  return back_project_depth(warp_nearest(depth_mm, affine, size), crop_intrinsics(k, affine, size));
}

namespace {

Eigen::Vector3d vec(const cv::Vec3f& v) {
  return {v[0], v[1], v[2]};
}

// Pairs (predicted object coordinate, camera point) at the mask's pixels with depth.
PointPairs dense_pairs(const CropPrediction& p, const cv::Mat& cam_xyz_m, double threshold) {
  PointPairs pairs;
  for (int v = 0; v < p.mask_prob.rows; ++v)
    for (int u = 0; u < p.mask_prob.cols; ++u) {
      const cv::Vec3f& cam = cam_xyz_m.at<cv::Vec3f>(v, u);
      if (p.mask_prob.at<float>(v, u) > threshold && cam[2] > 0)
        pairs.add(vec(p.obj_xyz_mm.at<cv::Vec3f>(v, u)), vec(cam));
    }
  return pairs;
}

// Camera points of a finer map (an integer multiple of the mask's size) inside the mask.
std::vector<Eigen::Vector3d> masked_points(const cv::Mat& mask_prob, const cv::Mat& cam_xyz,
                                           double threshold) {
  RDPN_CHECK(cam_xyz.rows % mask_prob.rows == 0) << cam_xyz.rows << " vs " << mask_prob.rows;
  const int f = cam_xyz.rows / mask_prob.rows;
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < cam_xyz.rows; ++v)
    for (int u = 0; u < cam_xyz.cols; ++u) {
      const cv::Vec3f& cam = cam_xyz.at<cv::Vec3f>(v, u);
      if (cam[2] > 0 && mask_prob.at<float>(v / f, u / f) > threshold) points.push_back(vec(cam));
    }
  return points;
}

}  // namespace

Pose dense_pose(const Pose& head, const CropPrediction& prediction, const cv::Mat& cam_xyz_m,
                const cv::Mat& cam_xyz_2m, const metrics::ModelPoints* model, double diameter_mm,
                const DenseFitOptions& options) {
  std::vector<Pose> candidates;
  if (options.source == PoseSource::kFit) {
    RansacOptions ransac = options.ransac;
    ransac.inlier_mm = options.inlier_fraction * diameter_mm;
    for (const RansacFit& fit :
         fit_rigid_ransac(dense_pairs(prediction, cam_xyz_m, options.mask_threshold), ransac))
      candidates.push_back(fit.cam_from_obj);
  }
  candidates.push_back(head);
  if (!options.icp) return candidates.front();  // the best fit, or the head when none
  // ICP from every candidate, in two rounds: a short ICP on a subsample of the depth points
  // ranks them, and the full ICP refines the best few. The pose that explains the most depth
  // points wins (the first on ties: fits before the head, better fits first). Measured on LM-O
  // driller and left out: adding to this score the share of predicted correspondences a pose
  // agrees with (worse), or a penalty on model points in front of the measured depth (no change).
  RDPN_CHECK(model != nullptr) << "ICP needs the model points";
  const std::vector<Eigen::Vector3d> observed =
      masked_points(prediction.mask_prob, cam_xyz_2m, options.mask_threshold);
  std::vector<Eigen::Vector3d> subsample;
  const size_t stride = std::max<size_t>(1, observed.size() / std::max(1, options.screen_points));
  for (size_t i = 0; i < observed.size(); i += stride) subsample.push_back(observed[i]);
  std::vector<std::pair<double, Pose>> screened;
  for (const Pose& start : candidates) {
    const IcpResult r = refine_icp(*model, subsample, start, options.screen_icp);
    screened.emplace_back(r.inlier_fraction, r.cam_from_obj);
  }
  std::stable_sort(screened.begin(), screened.end(),
                   [](const auto& l, const auto& r) { return l.first > r.first; });
  screened.resize(std::min(screened.size(), static_cast<size_t>(std::max(1, options.finalists))));
  Pose best = candidates.front();
  double best_score = -1;
  for (const auto& [screen_score, start] : screened) {
    const IcpResult refined = refine_icp(*model, observed, start, options.icp_options);
    if (refined.inlier_fraction > best_score) {
      best = refined.cam_from_obj;
      best_score = refined.inlier_fraction;
    }
  }
  return best;
}

}  // namespace rdpn::train
