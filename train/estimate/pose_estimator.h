#pragma once
// What `rdpn-train eval` and `infer` run: something that turns an RGB-D image and object boxes
// into poses. Two kinds exist: the RDPN network of a checkpoint (network_estimator.h) and a
// trivial baseline that gives the numbers a floor (baseline_estimator.h).
#include <array>
#include <string>
#include <vector>

#include "render/geometry/pose.h"
#include "render/io/bop_io.h"
#include "train/data/rgbd_io.h"

namespace rdpn::train {

/// An object to estimate: its id and its box (x, y, w, h in pixels, BOP's convention) with the
/// detector's score (1 for ground-truth boxes).
struct PoseRequest {
  int obj_id = 0;
  std::array<double, 4> bbox_xywh{};
  double score = 1;
  // The ground truth, for diagnostics only (eval --head-maps exact): the image's instances and
  // this request's index among them; none for detections and inference.
  const std::vector<GtInstance>* image_gt = nullptr;
  int gt_index = -1;
};

/// The estimate for one request: cam_from_obj (R, t in mm), the score carried over, and the
/// wall time spent on this object (its share of the batch it ran in), seconds.
struct PoseResult {
  int obj_id = 0;
  Pose cam_from_obj;
  double score = 1;
  double time_s = 0;
};

class PoseEstimator {
 public:
  virtual ~PoseEstimator() = default;
  /// One result per request, in the order of `requests`. Requests for objects this estimator
  /// does not know are an rdpn::Error naming the object (check obj_ids() first).
  virtual std::vector<PoseResult> estimate(const RgbdImage& image,
                                           const std::vector<PoseRequest>& requests) = 0;
  /// The objects it can estimate, sorted.
  virtual const std::vector<int>& obj_ids() const = 0;
  /// A short name for reports and the BOP results file ("rdpn", "baseline").
  virtual std::string name() const = 0;
};

}  // namespace rdpn::train
