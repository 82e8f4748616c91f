#pragma once
// `rdpn-train eval`: runs a PoseEstimator over the target instances of a BOP split and measures
// every estimate with the field's metrics (train/metrics/): ADD, ADD-S, ADD(-S), rotation and
// translation errors, MSSD, MSPD and VSD. A target without an estimate gets infinite errors:
// it counts as a failure, as in the papers.
//
// Targets: every ground-truth instance of the estimator's objects with visib_fract >=
// visib_fract_min (BOP's test targets use 0.1). Boxes: the ground truth's bbox_visib by default,
// or detections (BOP detections JSON) matched to targets per image and object, greedily in score
// order to the unmatched target of the smallest ADD(-S) error.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "render/geometry/pose.h"
#include "train/estimate/pose_estimator.h"
#include "train/report/bop_results.h"

namespace rdpn::train {

struct EvalOptions {
  std::filesystem::path split;       // DATASET/SPLIT
  std::filesystem::path models;      // models for the metrics; empty: DATASET/models
  std::filesystem::path detections;  // BOP detections JSON; empty: ground-truth boxes
  bool top1 = true;                  // detections: the best per (image, object), else all
  double visib_fract_min = 0.1;      // targets
  int max_images = 0;                // > 0: only the first N images (in scene, image order)
  bool vsd = true;                   // VSD renders two depth maps per target: the slowest metric
  int overlay_images = 8;            // images drawn with predicted and true outlines
  bool progress = true;              // progress bar on stderr
};

/// One target instance with its estimate (if any) and errors (mm, degrees, pixels; +infinity
/// when there is no estimate).
struct TargetEval {
  int scene_id = 0, im_id = 0, gt_index = 0, obj_id = 0;
  double visib_fract = 0;
  bool found = false;
  Pose gt, est;
  double score = 0;
  double add = 0, adds = 0, add_or_adds = 0;  // mm
  // ADD(-S) (mm) of the estimate with the true translation put in (what its rotation alone
  // costs) and with the true rotation put in (what its translation alone costs).
  double add_or_adds_true_t = 0, add_or_adds_true_r = 0;
  double re_deg = 0, te_mm = 0;
  double mssd = 0;          // mm
  double mspd = 0;          // px
  std::vector<double> vsd;  // one error per tau (empty when VSD is off)
};

struct ObjectFacts {
  double diameter_mm = 0;
  bool symmetric = false;
};

struct EvalResult {
  std::string method, dataset, split;
  int image_width = 640;
  int images = 0;
  std::vector<TargetEval> targets;
  std::vector<report::PoseEstimate> estimates;  // every estimate made (the BOP results file)
  std::map<int, ObjectFacts> objects;           // of the evaluated objects
  std::vector<double> vsd_taus;                 // fractions of the diameter
  double estimator_seconds = 0;                 // total time in the estimator
  int estimated_objects = 0;                    // estimates made
  std::vector<cv::Mat> overlays;                // predicted (green) and true (blue) outlines
  std::vector<std::string> overlay_captions;
};

EvalResult evaluate(PoseEstimator& estimator, const EvalOptions& options);

}  // namespace rdpn::train
