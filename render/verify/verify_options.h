#pragma once
// The options of a label verification run (verify.h): what to check and every tolerance.
#include <filesystem>
#include <limits>
#include <string>

#include "render/dataset/visibility_masks.h"
#include "render/geometry/pixel_convention.h"
#include "render/raycast/visibility_mode.h"

namespace rdpn {

/// Options of a verification run; tolerances in millimetres unless named otherwise.
struct VerifyOptions {
  std::filesystem::path dataset_dir;  // DATASET (holds camera.json, models/, SPLIT/)
  std::string split;                  // e.g. "train_pbr", "test"
  std::filesystem::path models_dir;   // empty: DATASET/models
  int default_anchors = 32;           // K, used only when models has no anchors.json
  // The rule mask_visib and scene_gt_info follow (dataset_labels.h): bop19 against the depth the
  // image was rendered with (the label file's, as its PNG reads back: `scenes`) or against the
  // depth PNG (`labels` on measured depth), per image whichever the files follow; or partition.
  VisibilityMode visibility = VisibilityMode::kBop19;
  double visib_delta_mm = kBop19DeltaMm;
  PixelConvention bop_pixels = PixelConvention::kOpenCv;  // of mask/, mask_visib/, gt_info
  // Scene ids to check: [scene_first, scene_last], inclusive (defaults: all).
  int scene_first = 0;
  int scene_last = std::numeric_limits<int>::max();

  double decode_tol_mm = 1e-3;       // |anchor[region-1] + residual - obj|
  double geometry_tol_mm = 0.01;     // |R obj + t - backproject(label depth)|
  double depth_png_extra_mm = 1e-3;  // PNG depth: |z - value*scale| <= scale/2 + this + rel*z
  double depth_png_rel = 1e-6;
  double labels_tol_mm = 1e-3;         // stored vs rendered object coordinates and depth
  double visib_fract_tol = 1e-6;       // stored vs recomputed visib_fract
  double anchor_vertex_tol_mm = 1e-3;  // an anchor's distance to the nearest model vertex
  double focal_min_px = 50, focal_max_px = 20000;
  double median_depth_rel_tol = 0.05;  // |median PNG depth / median rendered depth - 1|
  // Stored "no instance" pixels nearer than the rendered object by more than this are taken as
  // hidden by geometry outside the ground truth.
  double occluder_margin_mm = 0.01;
  int max_examples = 10;  // failure descriptions kept per check
};

}  // namespace rdpn
