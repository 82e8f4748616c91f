#pragma once
// The training set: an index over one or more BOP splits (instances with visib_fract above a
// threshold, optionally only some objects), the object table, and the making of samples. Frames
// are read from the split (rgb, depth, labels/*.exr); where a split has no label files (or with
// labels: render), the labels are rendered at the GT poses with rdpn_render's LabelRenderer.
#include <array>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "render/appearance/sensor_noise.h"
#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "train/data/object_table.h"
#include "train/data/sample.h"
#include "train/training/config.h"

namespace rdpn::train {

/// What Dataset::random_pose_sample traces after the target's projected box.
enum class HeadRender {
  kFrame,   // the whole image (the reference)
  kCrop,    // the window that the crop and the depth noise read: the samples of kFrame bit for bit
            // (the window is aligned to the tracer's 4 x 4 packets)
  kSparse,  // only the 4 x 4 blocks holding the pixels that the pose head's m x m maps read and
            // the pixels their depth noise reads: mask, region, residual, coord, xyz_out, uv and
            // the pose targets of kCrop bit for bit; rgb, xyz and xyz_fuse left zero (the pose
            // head reads none of them). Without augmentation (the head phase has none).
};

/// How Dataset::random_pose_sample renders its frames.
struct RandomPoseOptions {
  bool occluders = true;  // the frame's other instances stay, at their poses (false: alone)
  // The depth the head reads: a sensor model applied to the exact depth (holes at grazing angles
  // and edges, axial noise, quantisation), as the split's own depth images have; or none (exact).
  DepthNoiseModel depth_noise = DepthNoiseModel::structured_light();
  // Which pixels a sample traces (after the target's projected box, whose visible box decides
  // the crop): every render gives the same pose head inputs bit for bit.
  HeadRender render = HeadRender::kSparse;
};

struct InstanceRef {
  int split = 0;  // index into DataConfig::splits
  int scene_id = 0;
  int im_id = 0;
  int gt_index = 0;
  int obj_id = 0;
  std::array<double, 4> bbox_visib{};  // x, y, w, h (BOP)
};

class Dataset {
 public:
  /// Indexes the splits of `data`; throws rdpn::Error naming the file for anything missing or
  /// malformed, and when no instance passes the filters.
  Dataset(const DataConfig& data, const ObjectTableOptions& table_options);
  ~Dataset();
  Dataset(const Dataset&) = delete;
  Dataset& operator=(const Dataset&) = delete;

  size_t size() const { return instances_.size(); }
  const InstanceRef& instance(size_t index) const { return instances_.at(index); }
  const ObjectTable& objects() const { return table_; }
  const ObjectDb& db() const { return db_; }
  /// Frames whose labels are rendered (no label file, or labels: render).
  bool renders_labels(const InstanceRef& ref) const;

  /// The full frame of an instance, read (or rendered) now (thread-safe).
  Frame load_frame(const InstanceRef& ref) const;
  /// The same through a cache of the last data.cache_frames frames (thread-safe).
  std::shared_ptr<const Frame> frame(const InstanceRef& ref) const;
  /// The sample of instance `index` (thread-safe); `rng` as make_sample's.
  Sample sample(size_t index, const SampleOptions& options, Rng* rng) const;

  /// Makes random_pose_sample() available (builds the label renderer if it is not there yet).
  /// Call before any thread uses the dataset.
  void enable_random_poses(const RandomPoseOptions& options = {});
  /// Instance `index`'s object at a uniformly random rotation, at the instance's own translation
  /// with its depth times U(0.8, 1.25), rendered exactly in the instance's camera (black colour)
  /// with the frame's other instances at their poses as occluders (RandomPoseOptions::occluders)
  /// and the depth of RandomPoseOptions::depth_noise, cropped from its visible box with `rng`'s
  /// Dynamic Zoom-In: exact maps of unseen rotations for training the pose head (thread-safe).
  Sample random_pose_sample(size_t index, const SampleOptions& options, Rng& rng) const;

 private:
  struct Scene {
    ScenePaths paths;
    SceneGt gt;
    SceneCamera camera;
  };
  const Scene& scene(const InstanceRef& ref) const;

  /// The moved instance first, then the frame's other instances that can occlude it
  /// (RandomPoseOptions::occluders), at their poses.
  std::vector<GtInstance> random_pose_instances(const std::vector<GtInstance>& originals,
                                                int target, const GtInstance& moved,
                                                const Intrinsics& k) const;
  /// The exact labels of `instances` in the window `rect` of camera `k`'s image; with `blocks`
  /// (LabelPassOptions::only_blocks of the window) only there.
  LabelImage render_window(const Intrinsics& k, const std::vector<GtInstance>& instances,
                           const PixelRect& rect,
                           const std::vector<uint8_t>* blocks = nullptr) const;
  /// frame->instance, obj_xyz and depth_mm over frame->origin's window `window`, exact (depth:
  /// with the depth noise inside `visible`'s noise region) at the pixels that the m x m warps of
  /// `box` read (HeadRender::kSparse); other pixels may be background.
  void render_sparse(const PixelRect& window, const cv::Rect& visible, const CropBox& box, int m,
                     uint64_t noise_seed, Frame* frame) const;

  DataConfig data_;
  RandomPoseOptions random_poses_;
  std::map<int, double> bounding_radius_mm_;  // of every model about its origin (random poses)
  ObjectDb db_;
  ObjectTable table_;
  std::map<std::pair<int, int>, Scene> scenes_;  // (split, scene_id)
  std::vector<InstanceRef> instances_;
  std::unique_ptr<LabelRenderer> renderer_;  // only when some frame needs rendered labels
  // Decoded frames, keyed by (split, scene, image), evicted oldest first.
  mutable std::mutex cache_mutex_;
  mutable std::map<std::array<int, 3>, std::shared_ptr<const Frame>> cache_;
  mutable std::deque<std::array<int, 3>> cache_order_;
};

}  // namespace rdpn::train
