#pragma once
// `rdpn-train infer`: poses of the boxed objects of one RGB-D image.
//   inputs  rgb (PNG/JPG), depth (uint16 PNG; value x depth_scale = mm), camera (BOP camera.json:
//           fx, fy, cx, cy, width, height, depth_scale), boxes (JSON list of {"obj_id" (or BOP
//           detections' "category_id"), "bbox": [x, y, w, h], "score" (optional)})
//   outputs out/poses.json  [{obj_id, score, bbox, R (row-major 9), t (mm), time_s}]
//           out/overlay.png the predicted outlines on the image
#include <filesystem>
#include <vector>

#include "train/estimate/pose_estimator.h"

namespace rdpn::train {

struct InferOptions {
  std::filesystem::path rgb, depth, camera, boxes;
  double depth_scale = -1;  // > 0 overrides the camera file's depth_scale
  std::filesystem::path out = "infer";
};

/// Reads the boxes file; errors name the file, the entry and the key. Each box must have w, h > 0
/// and overlap the image of size width x height; each obj_id must be one of `known`.
std::vector<PoseRequest> read_boxes(const std::filesystem::path& file, int width, int height,
                                    const std::vector<int>& known);

class NetworkEstimator;

/// Runs `estimator` on the image and writes the outputs. Returns the estimates.
std::vector<PoseResult> infer(NetworkEstimator& estimator, const InferOptions& options);

}  // namespace rdpn::train
