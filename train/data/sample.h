#pragma once
// One training example (DESIGN.md section 5): the crop of one instance, its inputs and targets.
//
// Resolutions follow from the input size n: inputs at n x n, the fusion maps at n/8 (32 at 256)
// and the decoder's maps at m = n/4 (64 at 256: "Cxyz64", the UV map and every target).
// Tensor units (the tensor boundary of DESIGN.md section 3):
//   rgb      [3, n, n]  RGB / 255
//   xyz_*    [3, s, s]  camera xyz / xyz_scale_mm (default metres), times side / n with xyz_zoom
//                       (side: the crop's side in image pixels), 0 where depth is missing
//   uv       [2, m, m]  full-image pixel coordinates / (width, height)
//   mask     [1, m, m]  visible mask of the instance (0 / 1)
//   region   [m, m]     int64, 1 + nearest anchor at visible pixels, 0 elsewhere
//   residual [3, m, m]  (X_obj - anchor) / scale (object_table.h), 0 outside the mask
//   coord    [3, m, m]  (X_obj - bbox centre) / scale, 0 outside the mask (plain-coordinate mode)
//   rot_allo [3, 3], t_mm [3], site [3] (pose_encoding.h), k_org [3, 3], box [3] (cx, cy, side)
#include <torch/torch.h>

#include <opencv2/core.hpp>
#include <vector>

#include "render/geometry/camera.h"
#include "render/io/bop_io.h"
#include "render/io/label_file.h"
#include "render/util/random.h"
#include "train/data/augment.h"
#include "train/data/crop.h"
#include "train/data/object_table.h"

namespace rdpn::train {

/// One image with its labels, as read from a BOP split (or rendered). The maps hold the whole
/// image, or a window of it (the head phase renders only what a crop reads): map pixel (0, 0)
/// is image pixel `origin`, and `k` stays the whole image's camera.
struct Frame {
  cv::Mat bgr;       // CV_8UC3
  cv::Mat depth_mm;  // CV_32F, 0 = none
  cv::Mat instance;  // CV_32F (exact small integers: warpAffine has no int32), gt index + 1
  cv::Mat obj_xyz;   // CV_32FC3, object coordinates of the visible point, mm
  cv::Point origin{0, 0};
  Intrinsics k;
  std::vector<GtInstance> gt;
};

/// frame->instance and frame->obj_xyz from the maps of `labels` (rendered or read from a file).
void set_frame_labels(const LabelImage& labels, Frame* frame);

struct SampleOptions {
  int input_size = 256;
  bool k_crop = true;  // false: back-project the crop with K_org (the paper's ablation)
  double xyz_scale_mm = 1000.0;
  // true (the official loader): camera xyz also divided by the crop's zoom ratio n / side, the
  // SITE z target's divisor, so the input's z at the object is about that target.
  bool xyz_zoom = false;
  ZoomInOptions zoom;
  AugmentOptions augment;
  // true: only what the pose head reads is made (xyz_out, uv, the targets); rgb, xyz and
  // xyz_fuse are zero tensors of their shapes. Not with augmentation.
  bool head_inputs_only = false;
};

struct Sample {
  torch::Tensor rgb, xyz, xyz_fuse, xyz_out, uv;
  torch::Tensor mask, region, residual, coord;
  torch::Tensor rot_allo, t_mm, site, k_org, box;
  int64_t obj_row = 0;
};

/// The sample of instance `gt_index` of `frame` with box `bbox_xywh` (BOP convention). With
/// `rng`, Dynamic Zoom-In and augmentation (training); without, the box as given.
Sample make_sample(const Frame& frame, int gt_index, const double bbox_xywh[4],
                   const ObjectEntry& object, int64_t obj_row, const SampleOptions& options,
                   Rng* rng);
/// The same with the crop box already drawn (crop_box_from_bbox with the same `rng`, the draw
/// make_sample makes first): `rng` then only augments. The frame's maps must hold every pixel
/// the crop reads that lies in the image.
Sample make_sample_in_box(const Frame& frame, int gt_index, const CropBox& box,
                          const ObjectEntry& object, int64_t obj_row, const SampleOptions& options,
                          Rng* rng);

/// The inputs of one test-time crop (no labels: targets and pose tensors stay undefined; k_org
/// and box are set): box (x, y, w, h) as given, no augmentation. bgr CV_8UC3, depth CV_32F mm.
Sample make_test_sample(const cv::Mat& bgr, const cv::Mat& depth_mm, const Intrinsics& k,
                        const double bbox_xywh[4], int64_t obj_row, const SampleOptions& options);

/// CHW float tensor of an HWC float cv::Mat (copied).
torch::Tensor to_chw(const cv::Mat& image);

}  // namespace rdpn::train
