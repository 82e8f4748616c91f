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

/// How Dataset::random_pose_sample renders its frames.
struct RandomPoseOptions {
  bool occluders = true;  // the frame's other instances stay, at their poses (false: alone)
  // The depth the head reads: a sensor model applied to the exact depth (holes at grazing angles
  // and edges, axial noise, quantisation), as the split's own depth images have; or none (exact).
  DepthNoiseModel depth_noise = DepthNoiseModel::structured_light();
  // true: trace only the window of the image that the sample's crop and the depth noise read
  // (twice: the target's projected box for its visible box, then the crop); false: the whole
  // image. The samples are bit-identical (the window is aligned to the tracer's 4 x 4 packets).
  bool crop_window = true;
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
  /// The exact labels of `instances` in the window `rect` of camera `k`'s image.
  LabelImage render_window(const Intrinsics& k, const std::vector<GtInstance>& instances,
                           const PixelRect& rect) const;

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
