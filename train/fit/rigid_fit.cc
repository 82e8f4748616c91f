#include "train/fit/rigid_fit.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>

#include "render/util/random.h"

namespace rdpn::train {
namespace {

// Pairs whose spread is below this (mm^2, smallest singular value of the cross covariance) are
// treated as collinear: no rotation about their line is determined.
constexpr double kDegenerateSpread = 1e-6;

struct Score {
  int inliers = 0;
  double distance_sum = 0;  // over the inliers, mm

  bool better_than(const Score& other) const {
    return inliers != other.inliers ? inliers > other.inliers : distance_sum < other.distance_sum;
  }
};

Score score_of(const PointPairs& pairs, const Pose& pose, double inlier_mm,
               std::vector<int>* inliers) {
  Score score;
  if (inliers) inliers->clear();
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double d = (pose.apply(pairs.obj_mm[i]) - pairs.cam_mm[i]).norm();
    if (d >= inlier_mm) continue;
    ++score.inliers;
    score.distance_sum += d;
    if (inliers) inliers->push_back(static_cast<int>(i));
  }
  return score;
}

// Three distinct indices in [0, n), n >= 3.
std::array<int, 3> draw_three(Rng& rng, int n) {
  std::array<int, 3> s{};
  s[0] = rng.uniform_int(0, n - 1);
  do s[1] = rng.uniform_int(0, n - 1);
  while (s[1] == s[0]);
  do s[2] = rng.uniform_int(0, n - 1);
  while (s[2] == s[0] || s[2] == s[1]);
  return s;
}

}  // namespace

std::optional<Pose> fit_rigid(const PointPairs& pairs, const std::vector<int>& subset) {
  const size_t n = subset.empty() ? pairs.size() : subset.size();
  if (n < 3) return std::nullopt;
  const auto index = [&](size_t i) { return subset.empty() ? i : static_cast<size_t>(subset[i]); };
  Eigen::Vector3d obj_mean = Eigen::Vector3d::Zero(), cam_mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    obj_mean += pairs.obj_mm[index(i)];
    cam_mean += pairs.cam_mm[index(i)];
  }
  obj_mean /= static_cast<double>(n);
  cam_mean /= static_cast<double>(n);
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();  // sum (cam - mean)(obj - mean)^T
  for (size_t i = 0; i < n; ++i)
    cross += (pairs.cam_mm[index(i)] - cam_mean) * (pairs.obj_mm[index(i)] - obj_mean).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()(1) < kDegenerateSpread) return std::nullopt;
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  Pose pose;
  pose.R = svd.matrixU() * d * svd.matrixV().transpose();
  pose.t_mm = cam_mean - pose.R * obj_mean;
  return pose;
}

namespace {

// Least-squares refits of `pose` on its inliers (options.refits times, while >= 3 remain).
RansacFit refit_on_inliers(const PointPairs& pairs, Pose pose, const RansacOptions& options) {
  std::vector<int> inliers;
  score_of(pairs, pose, options.inlier_mm, &inliers);
  for (int r = 0; r < options.refits; ++r) {
    const std::optional<Pose> refit = fit_rigid(pairs, inliers);
    if (!refit) break;
    std::vector<int> next;
    score_of(pairs, *refit, options.inlier_mm, &next);
    if (next.size() < 3) break;
    pose = *refit;
    inliers = std::move(next);
  }
  return RansacFit{pose, static_cast<int>(inliers.size())};
}

}  // namespace

std::vector<RansacFit> fit_rigid_ransac(const PointPairs& pairs, const RansacOptions& options) {
  const int n = static_cast<int>(pairs.size());
  if (n < 3) return {};
  Rng rng(options.seed, static_cast<uint64_t>(n));
  std::vector<std::pair<Score, Pose>> tried;
  for (int it = 0; it < options.iterations; ++it) {
    const std::array<int, 3> s = draw_three(rng, n);
    const std::optional<Pose> pose = fit_rigid(pairs, {s[0], s[1], s[2]});
    if (!pose) continue;
    const Score score = score_of(pairs, *pose, options.inlier_mm, nullptr);
    if (score.inliers >= 3) tried.emplace_back(score, *pose);
  }
  // Best first; stable, so equal scores keep the order they were drawn in.
  std::stable_sort(tried.begin(), tried.end(),
                   [](const auto& l, const auto& r) { return l.first.better_than(r.first); });
  std::vector<RansacFit> fits;
  for (const auto& [score, pose] : tried) {
    if (static_cast<int>(fits.size()) >= std::max(1, options.hypotheses)) break;
    // Distinct before the refit (cheap) and after it (refits can converge to the same pose).
    const auto distinct = [&](const Pose& p) {
      return std::all_of(fits.begin(), fits.end(), [&](const RansacFit& f) {
        return metrics::rotation_error_deg(f.cam_from_obj.R, p.R) > options.distinct_deg;
      });
    };
    if (!distinct(pose)) continue;
    const RansacFit fit = refit_on_inliers(pairs, pose, options);
    if (distinct(fit.cam_from_obj)) fits.push_back(fit);
  }
  return fits;
}

Pose refine_icp(const metrics::ModelPoints& model,
                const std::vector<Eigen::Vector3d>& observed_cam_mm, const Pose& init,
                const IcpOptions& options) {
  Pose pose = init;
  const int iterations = std::max(1, options.iterations);
  const double shrink =
      iterations > 1 ? std::pow(options.end_mm / options.start_mm, 1.0 / (iterations - 1)) : 1.0;
  double reject_mm = options.start_mm;
  for (int it = 0; it < iterations; ++it, reject_mm *= shrink) {
    const Pose obj_from_cam = pose.inverse();
    PointPairs pairs;
    for (const Eigen::Vector3d& observed : observed_cam_mm) {
      const Eigen::Vector3d in_obj = obj_from_cam.apply(observed);
      const Eigen::Vector3d& nearest = model.points()[model.nearest(in_obj)];
      if ((nearest - in_obj).squaredNorm() < reject_mm * reject_mm) pairs.add(nearest, observed);
    }
    const std::optional<Pose> refit = fit_rigid(pairs);
    if (!refit) break;
    pose = *refit;
  }
  return pose;
}

}  // namespace rdpn::train
