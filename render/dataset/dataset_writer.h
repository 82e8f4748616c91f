#pragma once
// Writes BOP scenes: every file under a temporary name then renamed, and every scene in a
// temporary folder (".tmp-{scene_id:06d}") renamed to {scene_id:06d} when complete, so a scene
// folder that exists is complete and a re-run can skip it.
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "render/geometry/pixel_convention.h"
#include "render/io/bop_io.h"
#include "render/raycast/gt_info.h"
#include "render/raycast/label_renderer.h"

namespace rdpn {

/// One image of a scene with everything that is written for it.
struct FrameRecord {
  int im_id = 0;
  ImageCamera camera;
  std::vector<GtInstance> gt;
  RenderedFrame rendered;       // labels + amodal silhouettes
  cv::Mat rgb;                  // CV_8UC3, BGR (OpenCV order); empty: no rgb/ file
  std::vector<float> depth_mm;  // depth written to depth/ (sensor depth); empty: the clean depth
  // The BOP files' silhouettes: mask_visib/ (one per instance, CV_8U, 255 = visible) and the
  // amodal silhouettes of mask/ and scene_gt_info.json (empty: rendered.amodal).
  std::vector<cv::Mat> visible;
  std::vector<AmodalSilhouette> bop_amodal;
};

struct SceneWriterOptions {
  bool write_labels = true;                        // labels/{im_id:06d}.exr
  LabelFormat label_format = kDefaultLabelFormat;  // their version (label_file.h)
  LabelCompression label_compression = LabelCompression::kFast;
  bool write_depth = true;  // depth/{im_id:06d}.png
};

/// The lock file of scene `scene_id` (SPLIT/.lock-{scene_id:06d}): a run holds it while it
/// renders the scene (render/util/file_lock.h).
std::filesystem::path scene_lock_file(const std::filesystem::path& split_dir, int scene_id);

class SceneWriter {
 public:
  /// Starts scene `scene_id` of `split_dir` in a fresh temporary folder (a stale one from an
  /// interrupted run is removed first). Throws rdpn::Error if the folder cannot be made.
  SceneWriter(const std::filesystem::path& split_dir, int scene_id,
              const SceneWriterOptions& options = {});
  ~SceneWriter();  // an unfinished scene's temporary folder is removed
  SceneWriter(const SceneWriter&) = delete;
  SceneWriter& operator=(const SceneWriter&) = delete;

  /// Writes the frame's rgb, depth, mask, mask_visib and label files and remembers its
  /// scene_gt / scene_camera / scene_gt_info entries.
  void add_frame(const FrameRecord& frame);

  /// Writes scene_gt.json, scene_camera.json, scene_gt_info.json and renames the folder to its
  /// final name. Returns the final folder.
  std::filesystem::path finish();

 private:
  std::filesystem::path split_dir_;
  int scene_id_;
  SceneWriterOptions options_;
  ScenePaths temporary_;
  bool finished_ = false;
  SceneGt gt_;
  SceneCamera cameras_;
  SceneGtInfo gt_info_;
};

/// Sets frame.visible (and frame.bop_amodal under kBopToolkit) by BOP's bop19 rule against the
/// frame's clean depth as its depth PNG reads back (delta kBop19DeltaMm; visibility_masks.h):
/// what bop_toolkit's calc_gt_masks.py computes from clean depth PNGs. frame.rendered must be
/// `renderer`'s label pass through frame.camera over frame.gt and `extras`.
void set_bop_visibility(const LabelRenderer& renderer, const std::vector<ExtraInstance>& extras,
                        PixelConvention pixels, FrameRecord& frame);

/// Writes the per-image outputs of one frame into `paths` (mask/, mask_visib/, labels/, and
/// depth/ and rgb/ when given) and returns its scene_gt_info entries. Used by SceneWriter and by
/// label generation for existing datasets.
std::vector<GtInfo> write_frame_files(const ScenePaths& paths, const FrameRecord& frame,
                                      const SceneWriterOptions& options);

/// True when DATASET/SPLIT/{scene_id:06d} exists (a complete scene: see above).
bool scene_is_complete(const std::filesystem::path& split_dir, int scene_id);

}  // namespace rdpn
