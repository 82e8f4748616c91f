#pragma once
// A pose from the network's dense outputs and the measured depth, instead of (or after) the pose
// head: the predicted object coordinates of the pixels in the predicted mask are paired with the
// camera points of the depth there and fitted by RANSAC (rigid_fit.h), and the pose (fitted or
// the head's) can be refined by ICP of the model against the same depth points, from those
// poses and from rotations spread over SO(3), keeping the pose that explains the most depth
// points by position and colour (fit_score.h). This is the 3D-3D solve and the hypothesis
// verification of RGB-D estimators (PVN3D, FFB6D) applied to RDPN's maps; the head stays the
// default, as in the paper.
#include <opencv2/core.hpp>
#include <string>

#include "train/data/crop.h"
#include "train/data/object_table.h"
#include "train/fit/fit_score.h"
#include "train/fit/rigid_fit.h"
#include "train/model/net.h"

namespace rdpn::train {

/// Where the estimate's pose comes from.
enum class PoseSource {
  kHead,  // the network's pose head (allocentric 6D rotation, SITE translation)
  kFit,   // RANSAC 3D-3D fit of the predicted object coordinates to the depth (head on failure)
  // The official RDPN code's pose (RDPN6D GDRN.py forward(): TRANS_TYPE is set to "lsf" for
  // every call, so its test poses are this one, not the pose head's): one least-squares rigid fit
  // (Kabsch, reflection fixed) of anchor + residual to the depth's camera points over every pixel
  // whose mask probability is over 0.5; no RANSAC, no relative threshold (head on failure).
  kLeastSquares,
};
PoseSource parse_pose_source(const std::string& text, const std::string& where);
std::string to_string(PoseSource source);

/// RANSAC settings of the dense fit (see DenseFitOptions).
inline RansacOptions default_ransac() {
  RansacOptions options;
  options.iterations = 1000;
  options.hypotheses = 48;
  return options;
}

struct DenseFitOptions {
  PoseSource source = PoseSource::kHead;
  bool icp = false;               // refine the pose by ICP against the depth in the predicted mask
  double inlier_fraction = 0.15;  // RANSAC inlier distance as a fraction of the model diameter
  // A pixel is the object's where its mask probability (NetOutput::mask_prob) is over
  // min(mask_threshold, mask_relative x the crop's highest probability): a network that is unsure
  // everywhere (early in training) still gives its most confident pixels (0: the fixed threshold).
  double mask_threshold = 0.5;
  double mask_relative = 0.5;
  // 1000 minimal sets, up to 48 distinct hypotheses (each one an ICP start): on LM-O driller
  // (scripts/accuracy_lmo.sh) 1 / 6 / 24 / 48 / 128 hypotheses gave ADD(-S) 0.1 d of
  // 46 / 53 / 56 / 61 / 63 %, at about 0.1 / 0.15 / 0.25 / 0.2 / 0.45 s per object.
  RansacOptions ransac = default_ransac();
  // ICP runs from every fitted hypothesis and the head's pose: first a short ICP on at most
  // `screen_points` depth points ranks them, then `icp_options` refines the `finalists` best.
  IcpOptions screen_icp{10, 30.0, 10.0};
  int screen_points = 400;
  int finalists = 3;
  // ICP also starts from this many rotations spread over SO(3) at the observed points, screened
  // with the wider `spread_icp`: the network's fits of a flipped driller rarely hold the right
  // pose, and these starts do (LM-O driller, 0.1 d: 74.7 % without, 82.6 % with 64).
  int spread_starts = 64;
  IcpOptions spread_icp{20, 80.0, 10.0};
  IcpOptions icp_options;
  // The ICP results are ranked by the share of depth points they explain (fit_score.h): within
  // icp_options.end_mm of the model and, where the model has vertex colours, of the image colour
  // within this tolerance (0: depth only).
  double colour_tolerance = 0.2;
};

/// The network's dense prediction of one crop at the output resolution m (CV_32F, CV_32FC3):
/// mask probability, and object coordinates in mm (object frame) decoded from anchor + residual
/// (or plain coordinates) with the object's normalisation (object_table.h).
struct CropPrediction {
  cv::Mat mask_prob;   // [m, m] in [0, 1]
  cv::Mat obj_xyz_mm;  // [m, m] x 3
};

/// Sample `b` of a batch's output; `row` is the object's row of `table`.
CropPrediction decode_crop(const NetOutput& out, int64_t b, const ObjectTable& table, int64_t row);

/// Camera points (mm) of `box` at `size` x `size`: nearest-neighbour depth back-projected with
/// K_crop (whatever the network was fed), 0 where depth is missing. CV_32FC3.
cv::Mat crop_camera_xyz(const cv::Mat& depth_mm, const Intrinsics& k, const CropBox& box, int size);

/// What the fit sees of one crop besides the network's prediction.
/// Each map is read only by the step named beside it, and may be left empty without it.
struct CropObservation {
  cv::Mat cam_xyz_m;   // camera points at the output resolution m (crop_camera_xyz): RANSAC
  cv::Mat cam_xyz_2m;  // ...and at 2m: ICP and its score
  cv::Mat bgr_2m;      // the image at 2m (CV_8UC3, nearest neighbour): the colour test (empty:
                       // none)
};

/// The object as the fit reads it: the model the ICP score reads (its points are needed for ICP
/// only; its colours may be null), and its diameter (the RANSAC inlier distance).
struct FitModel : ScoredModel {
  double diameter_mm = 0;
};

/// The mask probability over which a pixel of `mask_prob` is the object's (see mask_relative).
double object_mask_threshold(const cv::Mat& mask_prob, const DenseFitOptions& options);

/// The pose of one crop by `options`, from `head` (the pose head's estimate), the prediction and
/// what the crop shows.
Pose dense_pose(const Pose& head, const CropPrediction& prediction,
                const CropObservation& observation, const FitModel& model,
                const DenseFitOptions& options);

}  // namespace rdpn::train
