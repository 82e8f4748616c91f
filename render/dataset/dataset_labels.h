#pragma once
// Label files for an existing BOP split (`rdpn-render labels`): for every image of
// DATASET/SPLIT/{scene_id:06d}, the ground-truth poses (scene_gt.json) are rendered with the
// image's own camera (scene_camera.json: cam_K, depth_scale) and written as
//
//   mask/{im_id:06d}_{gt_id:06d}.png        amodal silhouette (as `scenes` writes it)
//   mask_visib/{im_id:06d}_{gt_id:06d}.png  visible part (below)
//   labels/{im_id:06d}.exr                  label file (label_file.h), written last
//   scene_gt_info.json                      bop_toolkit's calc_gt_info fields, once per scene
//
// Nothing else of the split is written (rgb/, depth/, scene_gt.json, scene_camera.json and
// camera.json are only read).
//
// Visibility. The label file's `instance` channel is always the rendered instance-id pass: the
// labels describe the GT objects as rendered, whatever the sensor saw. mask_visib and the
// px_count_visib, bbox_visib and visib_fract of scene_gt_info.json follow one of two rules:
//   - bop19 (bop_toolkit visibility.estimate_visib_mask_gt, visib_mode "bop19", as its
//     calc_gt_masks.py and calc_gt_info.py use it): a silhouette pixel of an instance is visible
//     when d_model - d_measured <= delta or d_measured == 0, where d are *distances* along the
//     pixel ray (misc.depth_im_to_dist_im_fast), d_model is the instance rendered alone and
//     d_measured the depth PNG (value * depth_scale); compared in float32 as numpy does. The
//     rule is one-sided, as bop_toolkit's: an object in front of the measured surface is visible.
//     The masks of one image may overlap.
//   - partition: the instance-id pass (DESIGN.md section 3): the masks partition the pixels.
// bop19 (the default) compares with the depth PNG where the image has one, and with the rendered
// depth as its PNG would read back (depth_scale of scene_camera.json) where it has none. On a split
// that `rdpn-render scenes` rendered with clean depth this gives back the files it wrote.
// Pixel convention (geometry/pixel_convention.h): mask/, mask_visib/ and scene_gt_info.json are
// rendered with the pixel samples of `bop_pixels` (kBopToolkit: a second pass through the moved
// principal point; distances along the rays still use the image's cam_K, as bop_toolkit does);
// the label file is always the kOpenCv pass.
// px_count_valid counts the in-image silhouette pixels whose depth PNG value is > 0 (the rendered
// depth without a depth PNG), as calc_gt_info.py does.
//
// Existing files, resuming. A scene being written holds the marker file SCENE/.rdpn-labels-partial
// (made before its first output, removed after its scene_gt_info.json). A scene is
//   - in progress (marker present: an interrupted run): resumed. An image is complete when its
//     label file exists (written last, atomically); complete images are rendered again only for
//     scene_gt_info.json, their files are left as they are; the others are written again;
//   - complete (no marker, scene_gt_info.json and the label file of every image exist): skipped;
//   - fresh (no marker, none of the files above exist): written;
//   - otherwise it holds files that this run would replace: without `overwrite` the run stops
//     before writing anything and the error lists what exists, per scene and folder; with
//     `overwrite` those scenes (and complete ones) are written again, their old label files being
//     removed first so that an interrupted overwrite cannot mix old and new files.
// Every file is written under a temporary name and renamed (atomic_file.h). Images are rendered
// and written in parallel (TBB); the files do not depend on the thread count or the order.
//
// The visibility rules themselves are visibility_masks.h; reading depth PNGs, measured_depth.h.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "render/dataset/measured_depth.h"
#include "render/dataset/visibility_masks.h"
#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "render/raycast/visibility_mode.h"
#include "render/util/file_lock.h"

namespace rdpn {

class Progress;

struct LabelsDatasetOptions {
  std::filesystem::path dataset_dir;  // DATASET (models/, camera.json, SPLIT/)
  std::string split;                  // e.g. "test", "train_pbr"
  std::filesystem::path models_dir;   // empty: DATASET/models
  int anchors_k = 32;                 // used only when the models folder has no anchors.json
  VisibilityMode visibility = VisibilityMode::kBop19;
  PixelConvention bop_pixels = PixelConvention::kOpenCv;  // pixel samples of the BOP files
  double visib_delta_mm = 15.0;  // bop19 delta (bop_toolkit's calc_gt_info / calc_gt_masks: 15)
  bool overwrite = false;        // replace existing output files (see above)
  LabelFormat label_format = kDefaultLabelFormat;  // version of labels/*.exr (label_file.h)
  LabelCompression label_compression = LabelCompression::kFast;  // --label-compression
};

struct LabelsRunSummary {
  int scenes = 0;                  // scene folders of the split
  int scenes_written = 0;          // scenes written (fresh, resumed or overwritten) by this run
  int scenes_skipped = 0;          // complete scenes left as they were
  int scenes_resumed = 0;          // of scenes_written: in progress before this run
  int64_t images_total = 0;        // images of the split
  int64_t images_written = 0;      // images whose files this run wrote
  int64_t images_resumed = 0;      // complete images of resumed scenes, not written again
  int64_t images_bop19 = 0;        // of images_written: mask_visib by the bop19 rule
  int64_t images_partition = 0;    // of images_written: mask_visib by the instance-id partition
  std::vector<std::string> notes;  // one line per scene that was skipped or resumed
};

/// One run over a split. The constructor reads and checks everything before anything is written:
/// it throws rdpn::Error naming the file and field for a missing split, scene_gt.json or
/// scene_camera.json, an im_id without camera, an unknown obj_id, an image size that cannot be
/// found (no rgb/, gray/ or depth/ image and no DATASET/camera.json), existing files without
/// `overwrite` (the message lists them; nothing was written), or another labeler of the split
/// (labels_lock_file).
class DatasetLabeler {
 public:
  explicit DatasetLabeler(LabelsDatasetOptions options);
  ~DatasetLabeler();
  DatasetLabeler(const DatasetLabeler&) = delete;
  DatasetLabeler& operator=(const DatasetLabeler&) = delete;

  /// Images of the split (what `progress` counts).
  int64_t image_count() const;
  /// Renders and writes (once per DatasetLabeler); `progress` advances once per image (skipped
  /// ones included). Throws rdpn::Error for a depth PNG of the wrong size or type (the scene
  /// stays resumable).
  LabelsRunSummary run(Progress* progress = nullptr);

 private:
  struct Scene;
  LabelsDatasetOptions options_;
  std::unique_ptr<ObjectDb> db_;
  std::vector<std::unique_ptr<Scene>> scenes_;
  std::optional<FileLock> lock_;  // labels_lock_file of the split, held for the labeler's life
  bool ran_ = false;
};

/// SPLIT/.lock-labels: a DatasetLabeler holds it from its construction to its end; a second
/// labeler of the same split meanwhile throws rdpn::Error naming the split and the holder.
std::filesystem::path labels_lock_file(const std::filesystem::path& split_dir);

/// DatasetLabeler(options).run(progress).
LabelsRunSummary label_dataset(const LabelsDatasetOptions& options, Progress* progress = nullptr);

}  // namespace rdpn
