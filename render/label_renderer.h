#pragma once
// The label pass: one primary ray through each pixel centre of a frame gives depth, the visible
// instance, object coordinates, the nearest-anchor region and the residual (label_file.h); the
// amodal silhouette of every instance is completed by tracing, against that instance alone, only
// the pixels where another instance hid it or that lie outside the image (BOP's enlarged
// canvas). Labels are exact: never filtered or anti-aliased.
#include <array>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "render/bop_io.h"
#include "render/camera.h"
#include "render/label_file.h"
#include "render/object_db.h"
#include "render/ray_caster.h"

namespace rdpn {

/// The full silhouette of one instance rendered alone.
struct AmodalSilhouette {
  cv::Mat mask;  // CV_8U, image size, 255 inside the silhouette, 0 outside
  // On bop_toolkit's enlarged canvas (3 W x 3 H, the image at offset (W, H)):
  int px_count_all = 0;                         // silhouette pixels on the canvas
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};  // (x, y, w = max - min, h), image coordinates
};

struct RenderedFrame {
  LabelImage labels;                     // per-pixel maps of the visible surface
  std::vector<RayHit> hits;              // the primary hits behind `labels` (row-major)
  std::vector<AmodalSilhouette> amodal;  // one per instance, in instance order (empty if off)
};

struct LabelPassOptions {
  bool amodal = true;  // also compute amodal silhouettes
  TraceMode trace_mode = TraceMode::kPacket16;
};

class LabelRenderer {
 public:
  /// Builds one BVH per model of `db` (kept by reference: it must outlive the renderer).
  explicit LabelRenderer(const ObjectDb& db);

  /// Renders the labels of a frame: `instances` are the frame's ground truth (scene_gt.json),
  /// their index + 1 is the instance id in the maps. Thread-safe; parallel inside.
  RenderedFrame render(const Intrinsics& camera, const std::vector<GtInstance>& instances,
                       const LabelPassOptions& options = {}) const;

  /// The bare primary-ray pass over the same scene (hits only, no labels): the floor that the
  /// label pass is measured against.
  std::vector<RayHit> trace_primary(const Intrinsics& camera,
                                    const std::vector<GtInstance>& instances,
                                    TraceMode mode = TraceMode::kPacket16) const;

  const ObjectDb& db() const { return db_; }
  const RayCaster& caster() const { return caster_; }
  std::vector<MeshInstance> mesh_instances(const std::vector<GtInstance>& instances) const;

 private:
  const ObjectDb& db_;
  RayCaster caster_;
  std::map<int, int> mesh_of_obj_;  // obj_id -> caster mesh handle
};

/// Canvas rectangle of bop_toolkit's calc_gt_info: [-W, 2W) x [-H, 2H).
PixelRect bop_canvas(const Intrinsics& camera);

/// Conservative pixel rectangle containing the projection of the model's bounding box at
/// `cam_from_obj`, clipped to `canvas`; the whole canvas when the box reaches behind the camera.
PixelRect projected_box(const Intrinsics& camera, const ModelInfo& info, const Pose& cam_from_obj,
                        const PixelRect& canvas);

}  // namespace rdpn
