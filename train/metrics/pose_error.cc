#include "train/metrics/pose_error.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "render/util/error.h"

namespace rdpn::metrics {
namespace {

/// nanoflann's dataset interface over the model points (object frame, mm).
struct PointCloud {
  const std::vector<Eigen::Vector3d>& points;

  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t index, size_t dim) const {
    return points[index][static_cast<Eigen::Index>(dim)];
  }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox& /*box*/) const {
    return false;  // let nanoflann compute it
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>,
                                                   PointCloud, 3, size_t>;
constexpr size_t kLeafSize = 10;

/// Affine map x -> a x + b: the difference of two poses, est(x) - other(x) = a x + b.
struct PoseDifference {
  Eigen::Matrix3d a;
  Eigen::Vector3d b;

  PoseDifference(const Pose& est, const Pose& other)
      : a(est.R - other.R), b(est.t_mm - other.t_mm) {}
  double squared_norm_at(const Eigen::Vector3d& x) const { return (a * x + b).squaredNorm(); }
};

/// A strided sample of 64 to 128 point indices (all of them for fewer): cheap lower bounds for
/// min_over_max.
std::vector<size_t> sample_indices(size_t points) {
  const size_t stride = std::max<size_t>(1, points / 64);
  std::vector<size_t> indices;
  for (size_t i = 0; i < points; i += stride) indices.push_back(i);
  return indices;
}

/// Exactly min over candidates c of max over points i of cost(c, i) (cost >= 0). Candidates
/// are visited in the order of a lower bound (the max over a point sample), each stops as soon
/// as its running max reaches the best so far, and the search ends when the next lower bound
/// does. Only work is skipped: the result is the value the plain double loop over the same costs
/// gives.
template <class Cost>
double min_over_max(size_t candidates, size_t points, const Cost& cost) {
  const std::vector<size_t> sample = sample_indices(points);
  std::vector<double> lower(candidates, 0.0);
  for (size_t c = 0; c < candidates; ++c) {
    for (size_t i : sample) lower[c] = std::max(lower[c], cost(c, i));
  }
  std::vector<size_t> order(candidates);
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t l, size_t r) { return lower[l] < lower[r]; });

  double best = std::numeric_limits<double>::infinity();
  for (size_t c : order) {
    if (lower[c] >= best) break;
    double worst = lower[c];
    for (size_t i = 0; i < points && worst < best; ++i) worst = std::max(worst, cost(c, i));
    best = std::min(best, worst);
  }
  return best;
}

}  // namespace

double rotation_error_deg(const Eigen::Matrix3d& r_est, const Eigen::Matrix3d& r_gt) {
  const double cosine = 0.5 * ((r_est.transpose() * r_gt).trace() - 1.0);
  return std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / M_PI;
}

double translation_error_mm(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt) {
  return (t_est - t_gt).norm();
}

struct ModelPoints::Index {
  explicit Index(std::vector<Eigen::Vector3d> points_mm)
      : points(std::move(points_mm)),
        cloud{points},
        tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize)) {}

  /// Index of the model point nearest to `query` (object frame) and its squared distance (mm^2).
  std::pair<size_t, double> nearest(const Eigen::Vector3d& query) const {
    size_t index = 0;
    double squared = 0;
    nanoflann::KNNResultSet<double, size_t> result(1);
    result.init(&index, &squared);
    tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
    return {index, squared};
  }
  /// Distance (mm) from `query` (object frame) to the nearest model point.
  double nearest_distance(const Eigen::Vector3d& query) const {
    return std::sqrt(nearest(query).second);
  }

  const std::vector<Eigen::Vector3d> points;
  const PointCloud cloud;  // refers to `points`
  const KdTree tree;       // refers to `cloud`
};

ModelPoints::ModelPoints(std::vector<Eigen::Vector3d> points_mm) {
  if (points_mm.empty()) {
    throw_input_error("model points", "", "at least one point", "an empty set");
  }
  for (size_t i = 0; i < points_mm.size(); ++i) {
    if (!points_mm[i].allFinite()) {
      throw_input_error("model points", "point " + std::to_string(i), "finite coordinates (mm)",
                        "a non-finite value");
    }
  }
  index_ = std::make_shared<const Index>(std::move(points_mm));
}

size_t ModelPoints::nearest(const Eigen::Vector3d& query_obj_mm) const {
  return index_->nearest(query_obj_mm).first;
}

ModelPoints ModelPoints::from_mesh(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> points;
  points.reserve(mesh.vertices_mm.size());
  for (const Eigen::Vector3f& v : mesh.vertices_mm) points.push_back(v.cast<double>());
  return ModelPoints(std::move(points));
}

const std::vector<Eigen::Vector3d>& ModelPoints::points() const {
  return index_->points;
}

double ModelPoints::add(const Pose& est, const Pose& gt) const {
  const PoseDifference difference(est, gt);
  double sum = 0;
  for (const Eigen::Vector3d& x : points()) sum += std::sqrt(difference.squared_norm_at(x));
  return sum / static_cast<double>(size());
}

double ModelPoints::adds(const Pose& est, const Pose& gt) const {
  // |gt(x) - est(y)| = |est^-1(gt(x)) - y|: query the object-frame tree.
  const Pose est_from_gt = est.inverse() * gt;
  double sum = 0;
  for (const Eigen::Vector3d& x : points()) sum += index_->nearest_distance(est_from_gt.apply(x));
  return sum / static_cast<double>(size());
}

double ModelPoints::adds_brute_force(const Pose& est, const Pose& gt) const {
  // Estimated points in the camera frame, structure of arrays for a tight inner loop.
  const size_t n = size();
  std::vector<double> xs(n), ys(n), zs(n);
  for (size_t j = 0; j < n; ++j) {
    const Eigen::Vector3d p = est.apply(points()[j]);
    xs[j] = p.x();
    ys[j] = p.y();
    zs[j] = p.z();
  }
  double sum = 0;
  for (const Eigen::Vector3d& x : points()) {
    const Eigen::Vector3d g = gt.apply(x);
    double nearest = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < n; ++j) {
      const double dx = g.x() - xs[j], dy = g.y() - ys[j], dz = g.z() - zs[j];
      nearest = std::min(nearest, dx * dx + dy * dy + dz * dz);
    }
    sum += std::sqrt(nearest);
  }
  return sum / static_cast<double>(n);
}

double ModelPoints::mssd(const Pose& est, const Pose& gt,
                         const std::vector<Pose>& symmetries) const {
  RDPN_CHECK(!symmetries.empty()) << "mssd needs at least the identity symmetry";
  std::vector<PoseDifference> differences;
  differences.reserve(symmetries.size());
  for (const Pose& s : symmetries) differences.emplace_back(est, gt * s);
  const auto& x = points();
  const double squared = min_over_max(symmetries.size(), size(), [&](size_t c, size_t i) {
    return differences[c].squared_norm_at(x[i]);
  });
  return std::sqrt(squared);
}

double ModelPoints::mspd(const Pose& est, const Pose& gt, const std::vector<Pose>& symmetries,
                         const Intrinsics& k) const {
  RDPN_CHECK(!symmetries.empty()) << "mspd needs at least the identity symmetry";
  const auto& x = points();
  std::vector<double> u_est(size()), v_est(size());
  for (size_t i = 0; i < size(); ++i) {
    const Eigen::Vector2d uv = k.project(est.apply(x[i]));
    u_est[i] = uv.x();
    v_est[i] = uv.y();
  }
  std::vector<Pose> gt_symmetric;
  gt_symmetric.reserve(symmetries.size());
  for (const Pose& s : symmetries) gt_symmetric.push_back(gt * s);
  const double squared = min_over_max(symmetries.size(), size(), [&](size_t c, size_t i) {
    const Eigen::Vector2d uv = k.project(gt_symmetric[c].apply(x[i]));
    const double du = uv.x() - u_est[i], dv = uv.y() - v_est[i];
    return du * du + dv * dv;
  });
  return std::sqrt(squared);
}

}  // namespace rdpn::metrics
