#pragma once
// Pose errors of one estimate against the ground truth (bop_toolkit pose_error: re, te, add, adi,
// mssd, mspd). Poses map model to camera (X_cam = R X_obj + t), lengths in mm, projections in
// pixels with the project's pixel-centre convention (render/geometry/camera.h).
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "render/geometry/camera.h"
#include "render/geometry/mesh.h"
#include "render/geometry/pose.h"

namespace rdpn::metrics {

/// Rotation error in degrees (bop re): acos((tr(R_est^T R_gt) - 1) / 2), the cosine clamped to
/// [-1, 1]; in [0, 180].
double rotation_error_deg(const Eigen::Matrix3d& r_est, const Eigen::Matrix3d& r_gt);

/// Translation error (bop te): |t_est - t_gt| (mm).
double translation_error_mm(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt);

/// Model points (object frame, mm) with a k-d tree (nanoflann) over them built once, for ADD-S.
/// Immutable: copies share the points and the tree; every method is const and thread-safe.
/// The metrics are single-threaded (parallelise over instances).
class ModelPoints {
 public:
  /// Throws rdpn::Error for an empty set or a non-finite point.
  explicit ModelPoints(std::vector<Eigen::Vector3d> points_mm);
  /// The mesh's vertices (bop_toolkit evaluates on the vertices of models_eval/).
  static ModelPoints from_mesh(const TriangleMesh& mesh);

  const std::vector<Eigen::Vector3d>& points() const;
  size_t size() const { return points().size(); }
  /// Index of the point nearest to `query_obj_mm` (object frame, mm), by the k-d tree.
  size_t nearest(const Eigen::Vector3d& query_obj_mm) const;

  /// ADD (bop add): mean over points x of |est(x) - gt(x)| (mm).
  double add(const Pose& est, const Pose& gt) const;
  /// ADD-S (bop adi): mean over points x of min over points y of |gt(x) - est(y)| (mm), by the
  /// k-d tree (the exact nearest neighbour of est^-1(gt(x)) in the object frame), never brute
  /// force.
  double adds(const Pose& est, const Pose& gt) const;
  /// The same by an exhaustive O(N^2) search in the camera frame: the reference for tests and
  /// the benchmark.
  double adds_brute_force(const Pose& est, const Pose& gt) const;
  /// MSSD (BOP): min over symmetries S of max over x of |est(x) - gt(S x)| (mm). `symmetries`
  /// are object-frame transforms (symmetry_transforms), not empty (RDPN_CHECK). Exact: the
  /// minimum is searched with bounds from a point sample, which only skips work.
  double mssd(const Pose& est, const Pose& gt, const std::vector<Pose>& symmetries) const;
  /// MSPD (BOP): the same with the projections by `k` (pixels):
  /// min_S max_x |proj(est x) - proj(gt S x)|. Like bop_toolkit, points behind the camera are
  /// projected as they are (no clipping).
  double mspd(const Pose& est, const Pose& gt, const std::vector<Pose>& symmetries,
              const Intrinsics& k) const;

 private:
  struct Index;
  std::shared_ptr<const Index> index_;
};

}  // namespace rdpn::metrics
