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

#include "render/geometry/camera.h"
#include "render/io/bop_io.h"
#include "render/io/label_file.h"
#include "render/models/object_db.h"
#include "render/raycast/ray_caster.h"

namespace rdpn {

/// The full silhouette of one instance rendered alone.
struct AmodalSilhouette {
  cv::Mat mask;  // CV_8U, image size, 255 inside the silhouette, 0 outside
  // On bop_toolkit's enlarged canvas (3 W x 3 H, the image at offset (W, H)):
  int px_count_all = 0;                         // silhouette pixels on the canvas
  std::array<int, 4> bbox_obj{-1, -1, -1, -1};  // (x, y, w = max - min, h), image coordinates
};

struct RenderedFrame {
  LabelImage labels;  // per-pixel maps of the visible surface
  // Where `labels` may be non-zero (outside, `hits` are misses too), as the label pass left them.
  LabelExtent extent;
  std::vector<RayHit> hits;              // the primary hits behind `labels` (row-major)
  std::vector<AmodalSilhouette> amodal;  // one per instance, in instance order (empty if off)
};

/// Geometry that is not ground truth (floor, walls, distractors): it occludes and has depth but
/// carries no labels (instance 0) and no gt_info. `mesh` is a handle from add_extra_mesh.
using ExtraInstance = MeshInstance;

struct LabelPassOptions {
  bool amodal = true;  // also compute amodal silhouettes
  TraceMode trace_mode = TraceMode::kPacket16;
  // When set, only these 4 x 4 pixel blocks of the image are traced and labelled (the layout of
  // FrameScene::trace_blocks over the whole image: trace_blocks_per_row(image) blocks per band);
  // every other pixel is background. A traced pixel gets exactly the labels of the whole pass
  // (the same packets). Not with amodal silhouettes. For callers that read a few pixels only.
  const std::vector<uint8_t>* only_blocks = nullptr;
};

class LabelRenderer {
 public:
  /// Builds one BVH per model of `db` (kept by reference: it must outlive the renderer).
  explicit LabelRenderer(const ObjectDb& db);
  ~LabelRenderer();
  LabelRenderer(LabelRenderer&&) noexcept;

  /// Registers a mesh for extra (non-ground-truth) geometry; returns its handle for
  /// ExtraInstance::mesh. Not thread-safe: register everything before rendering.
  int add_extra_mesh(TriangleMesh mesh);
  const TriangleMesh& extra_mesh(int handle) const { return extra_meshes_.at(handle); }

  /// Renders the labels of a frame: `instances` are the frame's ground truth (scene_gt.json),
  /// their index + 1 is the instance id in the maps. Hits on `extras` have index
  /// instances.size() + j in RenderedFrame::hits, depth in the labels and instance 0.
  /// Thread-safe; parallel inside.
  RenderedFrame render(const Intrinsics& camera, const std::vector<GtInstance>& instances,
                       const LabelPassOptions& options = {},
                       const std::vector<ExtraInstance>& extras = {}) const;
  /// The same as render(), into `frame`: its buffers are reused when they have the right size
  /// (for callers that render many frames; allocating them is a large part of a frame's cost).
  /// Every map, hit and mask of `frame` is replaced. What the last render_into into `frame` left
  /// as background is taken to be background still and not written again: pixels outside a
  /// known frame.extent, and the pixels of an amodal mask outside its bbox_obj (all of them when
  /// its px_count_all is 0). A caller that changes labels or hits between calls must clear() the
  /// extent; one that draws into an amodal mask must give it pixels of its own (or set its
  /// px_count_all and bbox_obj to cover what it drew). An amodal mask whose pixels are shared
  /// with another cv::Mat is not written to but replaced by a new one. Thread-safe (on distinct
  /// frames).
  void render_into(const Intrinsics& camera, const std::vector<GtInstance>& instances,
                   const LabelPassOptions& options, const std::vector<ExtraInstance>& extras,
                   RenderedFrame& frame) const;

  /// The bare primary-ray pass over the same scene (hits only, no labels): the floor that the
  /// label pass is measured against.
  std::vector<RayHit> trace_primary(const Intrinsics& camera,
                                    const std::vector<GtInstance>& instances,
                                    TraceMode mode = TraceMode::kPacket16,
                                    const std::vector<ExtraInstance>& extras = {}) const;

  /// The frame's Embree scene: instances first (index i), then extras (index n + j).
  FrameScene frame_scene(const std::vector<GtInstance>& instances,
                         const std::vector<ExtraInstance>& extras = {}) const;
  /// Mesh of scene index `index` (as in RayHit::instance) of a frame built as above.
  const TriangleMesh& mesh_at(int index, const std::vector<GtInstance>& instances,
                              const std::vector<ExtraInstance>& extras) const;

  const ObjectDb& db() const { return db_; }
  /// The bounding box of object `obj_id`'s mesh vertices (min_mm, size_mm; what the pass bounds
  /// its rays with), whatever models_info.json says.
  const ModelInfo& mesh_box_of(int obj_id) const { return mesh_box_of_obj_.at(obj_id); }
  const RayCaster& caster() const { return caster_; }
  /// Scene instances of a frame: ground truth first, then extras (caster mesh handles).
  std::vector<MeshInstance> mesh_instances(const std::vector<GtInstance>& instances,
                                           const std::vector<ExtraInstance>& extras = {}) const;

 private:
  struct Scratch;
  class ScratchPool;

  const ObjectDb& db_;
  RayCaster caster_;
  std::map<int, int> mesh_of_obj_;            // obj_id -> caster mesh handle
  std::map<int, ModelInfo> mesh_box_of_obj_;  // obj_id -> bounding box of the mesh's vertices
  std::unique_ptr<ScratchPool> scratch_;      // working buffers of render_into, reused
  std::vector<TriangleMesh> extra_meshes_;    // by extra handle
  std::vector<int> caster_mesh_of_extra_;     // extra handle -> caster mesh handle
};

/// The camera of the window `rect` of `camera`'s image: the same rays, window pixel (0, 0) being
/// image pixel (rect.u0, rect.v0) (the principal point shifts with the window).
Intrinsics window_camera(const Intrinsics& camera, const PixelRect& rect);

/// Canvas rectangle of bop_toolkit's calc_gt_info: [-W, 2W) x [-H, 2H).
PixelRect bop_canvas(const Intrinsics& camera);

/// Conservative pixel rectangle containing the projection of the model's bounding box at
/// `cam_from_obj`, clipped to `canvas`; the whole canvas when the box reaches behind the camera.
PixelRect projected_box(const Intrinsics& camera, const ModelInfo& info, const Pose& cam_from_obj,
                        const PixelRect& canvas);

}  // namespace rdpn
