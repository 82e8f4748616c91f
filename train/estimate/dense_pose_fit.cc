#include "train/estimate/dense_pose_fit.h"

#include <algorithm>
#include <cstring>

#include <Eigen/Geometry>
#include <cmath>

#include "render/util/error.h"
#include "render/util/random.h"

namespace rdpn::train {

PoseSource parse_pose_source(const std::string& text, const std::string& where) {
  if (text == "head") return PoseSource::kHead;
  if (text == "fit") return PoseSource::kFit;
  if (text == "lsf") return PoseSource::kLeastSquares;
  throw_input_error(where, "pose source", "head, fit or lsf", text);
}

std::string to_string(PoseSource source) {
  switch (source) {
    case PoseSource::kFit:
      return "fit";
    case PoseSource::kLeastSquares:
      return "lsf";
    case PoseSource::kHead:
      break;
  }
  return "head";
}

CropPrediction decode_crop(const NetOutput& out, int64_t b, const ObjectTable& table, int64_t row) {
  const torch::Tensor mask = out.mask_prob[b][0].to(torch::kCPU).contiguous();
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

// Camera points (and colours, when `bgr` is given) of a finer map than the mask (an integer
// multiple of its size) inside the mask.
ObservedPoints masked_points(const cv::Mat& mask_prob, const cv::Mat& cam_xyz, const cv::Mat& bgr,
                             double threshold) {
  RDPN_CHECK(cam_xyz.rows % mask_prob.rows == 0) << cam_xyz.rows << " vs " << mask_prob.rows;
  RDPN_CHECK(bgr.empty() || (bgr.size() == cam_xyz.size() && bgr.type() == CV_8UC3))
      << "colour map " << bgr.cols << " x " << bgr.rows << " type " << bgr.type();
  const int f = cam_xyz.rows / mask_prob.rows;
  ObservedPoints points;
  for (int v = 0; v < cam_xyz.rows; ++v)
    for (int u = 0; u < cam_xyz.cols; ++u) {
      const cv::Vec3f& cam = cam_xyz.at<cv::Vec3f>(v, u);
      if (cam[2] <= 0 || mask_prob.at<float>(v / f, u / f) <= threshold) continue;
      points.cam_mm.push_back(vec(cam));
      if (bgr.empty()) continue;
      const cv::Vec3b& c = bgr.at<cv::Vec3b>(v, u);
      points.rgb.emplace_back(c[2] / 255.f, c[1] / 255.f, c[0] / 255.f);
    }
  return points;
}

// `count` rotations spread over SO(3) (uniform quaternions from a fixed seed), each placing the
// model's centroid behind the centroid of the observed points by a quarter of its diameter along
// the viewing ray: ICP starts that do not depend on the network.
std::vector<Pose> spread_poses(int count, const ObservedPoints& observed,
                               const metrics::ModelPoints& model, double diameter_mm) {
  std::vector<Pose> poses;
  if (observed.size() == 0) return poses;
  Eigen::Vector3d seen = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : observed.cam_mm) seen += p;
  seen /= static_cast<double>(observed.size());
  for (const Eigen::Vector3d& p : model.points()) centre += p;
  centre /= static_cast<double>(model.size());
  const Eigen::Vector3d target = seen + seen.normalized() * (diameter_mm / 4);
  Rng rng(7, 0);
  for (int i = 0; i < count; ++i) {
    // Shoemake's uniform random quaternion.
    const double u1 = rng.uniform(), u2 = 2 * M_PI * rng.uniform(), u3 = 2 * M_PI * rng.uniform();
    const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(u3), std::sqrt(1 - u1) * std::sin(u2),
                               std::sqrt(1 - u1) * std::cos(u2), std::sqrt(u1) * std::sin(u3));
    Pose pose;
    pose.R = q.normalized().toRotationMatrix();
    pose.t_mm = target - pose.R * centre;
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace

double object_mask_threshold(const cv::Mat& mask_prob, const DenseFitOptions& options) {
  if (options.mask_relative <= 0) return options.mask_threshold;
  double highest = 0;
  cv::minMaxLoc(mask_prob, nullptr, &highest);
  return std::min(options.mask_threshold, options.mask_relative * highest);
}

Pose dense_pose(const Pose& head, const CropPrediction& prediction,
                const CropObservation& observation, const FitModel& model,
                const DenseFitOptions& options) {
  const double threshold = object_mask_threshold(prediction.mask_prob, options);
  std::vector<Pose> candidates;
  if (options.source == PoseSource::kFit) {
    RansacOptions ransac = options.ransac;
    ransac.inlier_mm = options.inlier_fraction * model.diameter_mm;
    for (const RansacFit& fit :
         fit_rigid_ransac(dense_pairs(prediction, observation.cam_xyz_m, threshold), ransac))
      candidates.push_back(fit.cam_from_obj);
  }
  if (options.source == PoseSource::kLeastSquares) {
    constexpr double kOfficialMaskThreshold = 0.5;  // GDRN.py: mask_atten > 0.5
    const std::optional<Pose> fit =
        fit_rigid(dense_pairs(prediction, observation.cam_xyz_m, kOfficialMaskThreshold));
    if (fit) candidates.push_back(*fit);
  }
  candidates.push_back(head);
  if (!options.icp) return candidates.front();  // the best fit, or the head when none
  // ICP in two rounds: a short ICP on a subsample of the depth points from every candidate (the
  // network's, then the spread starts with their wider ICP) ranks them, and the full ICP refines
  // the best few. The pose that explains the most depth points (fit_score.h: on the model and of
  // its colour) wins, the first on ties (fits before the head, better fits first, the network's
  // before the spread starts). Measured on LM-O driller and left out: adding to this score the
  // share of predicted correspondences a pose agrees with (worse); a penalty on model points in
  // front of the measured depth, and ranking by the projected agreement of model and depth
  // (no gain at 0.1 d); extra starts turned 180 deg about the model's principal axes (no gain).
  RDPN_CHECK(model.points != nullptr) << "ICP needs the model points";
  const ObservedPoints observed =
      masked_points(prediction.mask_prob, observation.cam_xyz_2m, observation.bgr_2m, threshold);
  const ObservedPoints subsample =
      observed.every(std::max<size_t>(1, observed.size() / std::max(1, options.screen_points)));
  const ExplainOptions screen_explain{options.screen_icp.end_mm, options.colour_tolerance};
  const ExplainOptions explain{options.icp_options.end_mm, options.colour_tolerance};
  std::vector<std::pair<double, Pose>> screened;
  const auto screen = [&](const Pose& start, const IcpOptions& icp) {
    const Pose pose = refine_icp(*model.points, subsample.cam_mm, start, icp);
    screened.emplace_back(explained_share(model, subsample, pose, screen_explain), pose);
  };
  for (const Pose& start : candidates) screen(start, options.screen_icp);
  for (const Pose& start :
       spread_poses(options.spread_starts, observed, *model.points, model.diameter_mm))
    screen(start, options.spread_icp);
  std::stable_sort(screened.begin(), screened.end(),
                   [](const auto& l, const auto& r) { return l.first > r.first; });
  screened.resize(std::min(screened.size(), static_cast<size_t>(std::max(1, options.finalists))));
  Pose best = candidates.front();
  double best_score = -1;
  for (const auto& [screen_score, start] : screened) {
    const Pose pose = refine_icp(*model.points, observed.cam_mm, start, options.icp_options);
    const double score = explained_share(model, observed, pose, explain);
    if (score > best_score) {
      best = pose;
      best_score = score;
    }
  }
  return best;
}

}  // namespace rdpn::train
