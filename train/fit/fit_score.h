#pragma once
// How well a pose explains the depth observed in an object's predicted mask, for choosing among
// the ICP results of the depth fit (dense_pose_fit.h): the share of the observed points that lie
// on the posed model and, when the model has vertex colours, whose image colour matches the
// nearest vertex's. The colour test tells apart poses that fit the visible depth equally well
// (a flipped driller puts its black battery where the image shows the green body).
// Plain C++ (Eigen, the model's k-d tree); lengths in mm, colours RGB in [0, 1].
#include <Eigen/Core>
#include <vector>

#include "render/geometry/pose.h"
#include "train/metrics/pose_error.h"

namespace rdpn::train {

/// Points seen in a crop: camera frame, mm, and their image colours (the same order), or no
/// colours at all (rgb empty).
struct ObservedPoints {
  std::vector<Eigen::Vector3d> cam_mm;
  std::vector<Eigen::Vector3f> rgb;

  size_t size() const { return cam_mm.size(); }
  bool has_colours() const { return !rgb.empty(); }
  /// Every `stride`-th point (stride >= 1), colours included.
  ObservedPoints every(size_t stride) const;
};

/// A model as the score reads it: its points (k-d tree) and, optionally, one colour per point.
struct ScoredModel {
  const metrics::ModelPoints* points = nullptr;
  const std::vector<Eigen::Vector3f>* rgb = nullptr;  // null or empty: no colours

  bool has_colours() const { return rgb != nullptr && !rgb->empty(); }
};

struct ExplainOptions {
  double inlier_mm = 6.0;  // a point lies on the model when its nearest model point is closer
  // ...and, when this is > 0 and both sides have colours, its colour differs from the nearest
  // model point's, times a gain, by less than this in every channel.
  double colour_tolerance = 0.0;
};

/// Share in [0, 1] of `observed` that the model at `cam_from_obj` explains. The gain (the light's
/// brightness scales the model's colours) is the least-squares one over the points that lie on
/// the model, one for all channels: a gain per channel would let a dark model part pass for a
/// coloured one. 0 for no points.
double explained_share(const ScoredModel& model, const ObservedPoints& observed,
                       const Pose& cam_from_obj, const ExplainOptions& options);

}  // namespace rdpn::train
