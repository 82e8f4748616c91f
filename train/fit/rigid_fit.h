#pragma once
// Rigid poses from 3D points, for turning the network's dense object coordinates and the
// measured depth into a pose (the 3D-3D solve of RGB-D pose estimators such as PVN3D), and for
// refining a pose against the depth:
//   fit_rigid         least squares over pairs (Kabsch / Umeyama without scale);
//   fit_rigid_ransac  the same, robust to wrong pairs (minimal sets of 3, a deterministic seed);
//   refine_icp        trimmed point-to-point ICP of model points against observed points
//                     (how well the result explains them: fit_score.h).
// Every pose maps model to camera (X_cam = R X_obj + t, render/geometry/pose.h); lengths in mm.
// Plain Eigen and nanoflann (no LibTorch); deterministic for the same inputs and seed.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "render/geometry/pose.h"
#include "train/metrics/pose_error.h"

namespace rdpn::train {

/// Paired points: obj_mm[i] (object frame) should land on cam_mm[i] (camera frame).
struct PointPairs {
  std::vector<Eigen::Vector3d> obj_mm;
  std::vector<Eigen::Vector3d> cam_mm;

  size_t size() const { return obj_mm.size(); }
  void add(const Eigen::Vector3d& obj, const Eigen::Vector3d& cam) {
    obj_mm.push_back(obj);
    cam_mm.push_back(cam);
  }
};

/// The rotation and translation that minimise sum_i |R obj_i + t - cam_i|^2 over the pairs
/// `subset` indexes (all pairs when empty), with the reflection case fixed (det R = +1).
/// Empty when fewer than 3 pairs are given or they are (nearly) collinear.
std::optional<Pose> fit_rigid(const PointPairs& pairs, const std::vector<int>& subset = {});

struct RansacOptions {
  int iterations = 200;        // minimal sets of 3 pairs tried
  double inlier_mm = 20.0;     // a pair is an inlier when |R obj + t - cam| < this
  int refits = 3;              // least-squares refits on the inliers of each returned hypothesis
  int hypotheses = 1;          // at most this many are returned...
  double distinct_deg = 30.0;  // ...each rotated more than this from every better one
  uint64_t seed = 1;           // the minimal sets are drawn from Rng(seed, pairs.size())
};

struct RansacFit {
  Pose cam_from_obj;
  int inliers = 0;  // of the final pose, at options.inlier_mm
};

/// RANSAC over minimal sets of 3 pairs, ranked by most inliers, ties broken by the lower sum of
/// inlier distances. Returns the best hypothesis and, up to `hypotheses`, the next best ones
/// that differ from every better returned one by more than `distinct_deg` of rotation (before
/// and after their refit); each is refitted by least squares on its inliers, `refits` times. Best
/// first; empty when no hypothesis has 3 inliers (fewer than 3 pairs, or all degenerate).
std::vector<RansacFit> fit_rigid_ransac(const PointPairs& pairs, const RansacOptions& options);

struct IcpOptions {
  int iterations = 30;
  double start_mm = 30.0;  // the pair-rejection distance of the first iteration...
  double end_mm = 6.0;     // ...shrinks geometrically to this one at the last
};

/// Trimmed point-to-point ICP: each observed point (camera frame) is paired with its nearest
/// model point (by the model's k-d tree, in the object frame of the current pose), pairs farther
/// than the iteration's distance are dropped, and the pose is refitted. Stops early, keeping the
/// last pose, when an iteration keeps fewer than 3 pairs.
Pose refine_icp(const metrics::ModelPoints& model,
                const std::vector<Eigen::Vector3d>& observed_cam_mm, const Pose& init,
                const IcpOptions& options);

}  // namespace rdpn::train
