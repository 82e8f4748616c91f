#pragma once
// Writes BOP scenes: every file under a temporary name then renamed, and every scene in a
// temporary folder (".tmp-{scene_id:06d}") renamed to {scene_id:06d} when complete, so a scene
// folder that exists is complete and a re-run can skip it.
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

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
};

struct SceneWriterOptions {
  bool write_labels = true;  // labels/{im_id:06d}.exr
  bool write_depth = true;   // depth/{im_id:06d}.png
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

/// Writes the per-image outputs of one frame into `paths` (mask/, mask_visib/, labels/, and
/// depth/ and rgb/ when given) and returns its scene_gt_info entries. Used by SceneWriter and by
/// label generation for existing datasets.
std::vector<GtInfo> write_frame_files(const ScenePaths& paths, const FrameRecord& frame,
                                      const SceneWriterOptions& options);

/// True when DATASET/SPLIT/{scene_id:06d} exists (a complete scene: see above).
bool scene_is_complete(const std::filesystem::path& split_dir, int scene_id);

}  // namespace rdpn
