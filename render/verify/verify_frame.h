#pragma once
// One image as label verification sees it (verify.h): the stored files and the ground truth
// rendered again. Images are row-major, width x height of the camera; depths in millimetres.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "render/io/bop_io.h"
#include "render/io/label_file.h"
#include "render/raycast/label_renderer.h"

namespace rdpn {

/// Everything verification reads and renders for one image.
struct VerifyFrame {
  int scene_id = 0;
  int im_id = 0;
  ImageCamera camera;
  std::vector<GtInstance> gt;
  std::vector<GtInfo> gt_info;  // stored scene_gt_info.json entries (may be missing: empty)
  bool has_gt_info = false;
  LabelImage stored;                // labels/{im_id:06d}.exr
  std::vector<float> depth_png_mm;  // depth/{im_id:06d}.png * depth_scale in float32 (bop_toolkit)
  std::vector<cv::Mat> mask;        // mask/, CV_8U, one per instance
  std::vector<cv::Mat> mask_visib;  // mask_visib/, CV_8U, one per instance
  cv::Mat rgb;                      // rgb/ (BGR) when present, else empty
  RenderedFrame rendered;           // the GT poses rendered again (hits left empty)
  // The BOP files as the visibility rule and pixel convention of VerifyOptions give them:
  std::vector<AmodalSilhouette> bop_amodal;  // mask/ (rendered.amodal under kOpenCv)
  std::vector<cv::Mat> bop_visib;            // mask_visib/, CV_8U, one per instance
  const char* visib_depth = "";              // bop19: which depth bop_visib compared with
  // rendered.labels.instance with pixels hidden by geometry outside the ground truth set to 0.
  std::vector<uint32_t> reference_instance;
};

}  // namespace rdpn
