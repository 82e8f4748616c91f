#include "train/training/dataset.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <opencv2/imgproc.hpp>

#include "render/io/label_file.h"
#include "render/raycast/visible_box.h"
#include "render/util/error.h"
#include "train/data/rgbd_io.h"

namespace rdpn::train {
namespace fs = std::filesystem;

namespace {

// DATASET/SPLIT without a trailing separator, so that parent_path() is DATASET.
fs::path split_folder(const std::string& text) {
  fs::path dir = fs::path(text).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  return dir;
}

constexpr int kNoiseMargin = 16;

// The region of a map of `width` x `height` pixels that gets depth noise for the visible box
// `visible` (both in the map's pixels): the box and its margin, clipped to the map.
cv::Rect noise_roi(const cv::Rect& visible, int width, int height) {
  return cv::Rect(visible.x - kNoiseMargin, visible.y - kNoiseMargin,
                  visible.width + 2 * kNoiseMargin, visible.height + 2 * kNoiseMargin) &
         cv::Rect(0, 0, width, height);
}

// The camera of `roi` of camera `k`'s image (the depth noise's pixels and hashes are the region's).
Intrinsics roi_camera(const Intrinsics& k, const cv::Rect& roi) {
  return window_camera(k, {roi.x, roi.y, roi.x + roi.width, roi.y + roi.height});
}

// The exact depth of `labels` (CV_32F, mm) with `model`'s sensor noise applied inside the box
// `visible` and a margin of 16 pixels (where the head reads depth: its input is multiplied by the
// mask, which the head phase's corruption dilates by at most a few pixels), exact outside it; the
// noise of that region costs a fraction of the whole image's.
cv::Mat depth_with_noise_around(const LabelImage& labels, const Intrinsics& k,
                                const cv::Rect& visible, const DepthNoiseModel& model,
                                uint64_t seed) {
  cv::Mat depth =
      cv::Mat(labels.height, labels.width, CV_32F, const_cast<float*>(labels.depth_mm.data()))
          .clone();
  const cv::Rect roi = noise_roi(visible, labels.width, labels.height);
  const Intrinsics sub = roi_camera(k, roi);
  const cv::Mat region = depth(roi).clone();
  const std::vector<float> clean(region.begin<float>(), region.end<float>());
  const std::vector<float> noisy = apply_depth_noise(clean, cv::Mat(), sub, model, seed);
  cv::Mat(roi.height, roi.width, CV_32F, const_cast<float*>(noisy.data())).copyTo(depth(roi));
  return depth;
}

// `rect` grown outward to multiples of 4 and clipped to `image`: the tracer's 4 x 4 packets of
// such a window hold the rays they hold in the whole image, so its hits are the whole image's.
// `image` starts at (0, 0).
PixelRect packet_aligned(const PixelRect& rect, const PixelRect& image) {
  PixelRect r{std::max(rect.u0, 0), std::max(rect.v0, 0), std::min(rect.u1, image.u1),
              std::min(rect.v1, image.v1)};
  r.u0 -= r.u0 % 4;
  r.v0 -= r.v0 % 4;
  r.u1 = std::min(image.u1, (r.u1 + 3) / 4 * 4);
  r.v1 = std::min(image.v1, (r.v1 + 3) / 4 * 4);
  return r;
}

PixelRect unite(const PixelRect& a, const PixelRect& b) {
  return {std::min(a.u0, b.u0), std::min(a.v0, b.v0), std::max(a.u1, b.u1), std::max(a.v1, b.v1)};
}

// The pixels a crop's warps read (crop_source_rect) as a PixelRect.
PixelRect crop_rect(const CropBox& box) {
  const cv::Rect r = crop_source_rect(box);
  return {r.x, r.y, r.x + r.width, r.y + r.height};
}

// The pixels depth_with_noise_around reads for the visible box `r` (before clipping).
PixelRect noise_rect(const cv::Rect& r) {
  return {r.x - kNoiseMargin, r.y - kNoiseMargin, r.x + r.width + kNoiseMargin,
          r.y + r.height + kNoiseMargin};
}

}  // namespace

Dataset::Dataset(const DataConfig& data, const ObjectTableOptions& table_options) : data_(data) {
  if (data_.splits.empty()) throw_input_error("", "data.splits", "at least one BOP split", "none");
  // Every split first: a missing split is reported as itself, not as a missing models folder.
  for (const std::string& split : data_.splits) {
    if (!fs::is_directory(split_folder(split)))
      throw_input_error("", "data.splits", "BOP split folders", "'" + split + "' (no such folder)");
  }
  const fs::path models = data_.models.empty()
                              ? split_folder(data_.splits[0]).parent_path() / "models"
                              : fs::path(data_.models);
  db_ = ObjectDb::load(models, table_options.anchors);
  const std::set<int> wanted(data_.obj_ids.begin(), data_.obj_ids.end());
  for (const int obj_id : wanted) {
    if (!db_.contains(obj_id))
      throw_input_error(models.string(), "data.obj_ids", "ids of objects in this models folder",
                        std::to_string(obj_id));
  }
  std::set<int> used;
  bool need_renderer = false;
  for (size_t split = 0; split < data_.splits.size(); ++split) {
    const fs::path split_dir = split_folder(data_.splits[split]);
    const std::vector<int> scene_ids = list_scene_ids(split_dir);
    if (scene_ids.empty())
      throw_input_error(split_dir.string(), "", "scene folders {scene_id:06d}", "none");
    std::pair<int, int> size{0, 0};
    for (const int scene_id : scene_ids) {
      Scene s;
      s.paths.dir = split_dir / zero_padded6(scene_id);
      s.gt = read_scene_gt(s.paths.scene_gt());
      if (size.first == 0) size = split_image_size(split_dir, s.paths, s.gt);
      s.camera = read_scene_camera(s.paths.scene_camera(), size.first, size.second);
      const SceneGtInfo info = read_scene_gt_info(s.paths.scene_gt_info());
      for (const auto& [im_id, instances] : s.gt) {
        const auto it = info.find(im_id);
        if (it == info.end() || it->second.size() != instances.size())
          throw_input_error(s.paths.scene_gt_info().string(), std::to_string(im_id),
                            std::to_string(instances.size()) + " instances as in scene_gt.json",
                            it == info.end() ? "none" : std::to_string(it->second.size()));
        if (!s.camera.count(im_id))
          throw_input_error(s.paths.scene_camera().string(), std::to_string(im_id), "an entry",
                            "none");
        const bool has_labels = fs::exists(s.paths.labels(im_id));
        if (data_.labels == "files" && !has_labels)
          throw_input_error(s.paths.labels(im_id).string(), "", "a label file (data.labels: files)",
                            "none");
        for (size_t g = 0; g < instances.size(); ++g) {
          const GtInfo& gi = it->second[g];
          if (gi.visib_fract <= data_.visib_fract_min || gi.bbox_visib[2] <= 0) continue;
          if (!wanted.empty() && !wanted.count(instances[g].obj_id)) continue;
          if (!db_.contains(instances[g].obj_id))
            throw_input_error(s.paths.scene_gt().string(), "obj_id",
                              "an object of " + models.string(),
                              std::to_string(instances[g].obj_id));
          InstanceRef ref;
          ref.split = static_cast<int>(split);
          ref.scene_id = scene_id;
          ref.im_id = im_id;
          ref.gt_index = static_cast<int>(g);
          ref.obj_id = instances[g].obj_id;
          for (int c = 0; c < 4; ++c) ref.bbox_visib[c] = gi.bbox_visib[c];
          instances_.push_back(ref);
          used.insert(ref.obj_id);
          need_renderer = need_renderer || !has_labels || data_.labels == "render";
        }
      }
      scenes_.emplace(std::make_pair(static_cast<int>(split), scene_id), std::move(s));
    }
  }
  if (data_.max_instances > 0 && instances_.size() > static_cast<size_t>(data_.max_instances)) {
    instances_.resize(data_.max_instances);
    used.clear();
    for (const auto& ref : instances_) used.insert(ref.obj_id);
  }
  if (instances_.empty())
    throw_input_error(data_.splits[0], "instances",
                      "at least one with visib_fract > " + std::to_string(data_.visib_fract_min),
                      "none");
  table_ = make_object_table(db_, std::vector<int>(used.begin(), used.end()), table_options);
  if (need_renderer) renderer_ = std::make_unique<LabelRenderer>(db_);
}

Dataset::~Dataset() = default;

const Dataset::Scene& Dataset::scene(const InstanceRef& ref) const {
  return scenes_.at({ref.split, ref.scene_id});
}

bool Dataset::renders_labels(const InstanceRef& ref) const {
  return data_.labels == "render" || !fs::exists(scene(ref).paths.labels(ref.im_id));
}

Frame Dataset::load_frame(const InstanceRef& ref) const {
  const Scene& s = scene(ref);
  const ImageCamera& camera = s.camera.at(ref.im_id);
  Frame frame;
  frame.k = camera.intrinsics;
  frame.gt = s.gt.at(ref.im_id);
  const int w = frame.k.width, h = frame.k.height;
  RgbdImage image = read_bop_rgbd(s.paths, ref.im_id, camera);
  frame.bgr = std::move(image.bgr);
  frame.depth_mm = std::move(image.depth_mm);
  LabelImage labels;
  if (renders_labels(ref)) {
    LabelPassOptions options;
    options.amodal = false;
    labels = renderer_->render(frame.k, frame.gt, options).labels;
  } else {
    labels = read_label_exr(s.paths.labels(ref.im_id), w, h);
  }
  set_frame_labels(labels, &frame);
  return frame;
}

std::shared_ptr<const Frame> Dataset::frame(const InstanceRef& ref) const {
  const std::array<int, 3> key{ref.split, ref.scene_id, ref.im_id};
  if (data_.cache_frames > 0) {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    const auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
  }
  auto loaded = std::make_shared<const Frame>(load_frame(ref));
  if (data_.cache_frames > 0) {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (cache_.emplace(key, loaded).second) cache_order_.push_back(key);
    while (cache_order_.size() > static_cast<size_t>(data_.cache_frames)) {
      cache_.erase(cache_order_.front());
      cache_order_.pop_front();
    }
  }
  return loaded;
}

Sample Dataset::sample(size_t index, const SampleOptions& options, Rng* rng) const {
  const InstanceRef& ref = instances_.at(index);
  const std::shared_ptr<const Frame> loaded = frame(ref);
  const Frame& frame = *loaded;
  const int row = table_.row(ref.obj_id);
  return make_sample(frame, ref.gt_index, ref.bbox_visib.data(), table_.entries[row], row, options,
                     rng);
}

void Dataset::enable_random_poses(const RandomPoseOptions& options) {
  random_poses_ = options;
  if (!renderer_) renderer_ = std::make_unique<LabelRenderer>(db_);
  for (const auto& [id, object] : db_.objects()) {
    double radius = 0;
    for (const auto& v : object.mesh.vertices_mm)
      radius = std::max(radius, static_cast<double>(v.norm()));
    bounding_radius_mm_[id] = radius;
  }
}

namespace {

// The image circle (centre, radius; pixels) that holds the projection of a sphere of `radius_mm`
// about the origin of an object at `t_mm`; radius infinite when the sphere reaches the camera.
struct ImageCircle {
  Eigen::Vector2d centre;
  double radius = 0;
};
ImageCircle bounding_circle(const Eigen::Vector3d& t_mm, double radius_mm, const Intrinsics& k) {
  ImageCircle c;
  if (t_mm.z() <= radius_mm) {
    c.radius = std::numeric_limits<double>::infinity();
    return c;
  }
  c.centre = Eigen::Vector2d(k.fx * t_mm.x() / t_mm.z() + k.cx, k.fy * t_mm.y() / t_mm.z() + k.cy);
  // A sphere seen from distance z subtends at most asin(r / z) from its centre's ray; tan of
  // that, times the focal length, bounds its image about the centre's projection, plus the
  // stretch of off-axis projection (1 / cos^2 of the centre's angle).
  const double tan_half = radius_mm / std::sqrt(t_mm.z() * t_mm.z() - radius_mm * radius_mm);
  const double off_axis = 1 + t_mm.head<2>().squaredNorm() / (t_mm.z() * t_mm.z());
  c.radius = std::max(k.fx, k.fy) * tan_half * off_axis * 1.1 + 2;
  return c;
}

}  // namespace

std::vector<GtInstance> Dataset::random_pose_instances(const std::vector<GtInstance>& originals,
                                                       int target, const GtInstance& moved,
                                                       const Intrinsics& k) const {
  std::vector<GtInstance> out{moved};
  if (!random_poses_.occluders) return out;
  // Occluders that can cover some of the target: the others' bounding circles that meet its
  // own (a few pixels wider: the depth noise reads a margin around it). The rest are not traced.
  const ImageCircle own =
      bounding_circle(moved.cam_from_obj.t_mm, bounding_radius_mm_.at(moved.obj_id), k);
  for (size_t i = 0; i < originals.size(); ++i) {
    if (static_cast<int>(i) == target) continue;
    const ImageCircle other = bounding_circle(originals[i].cam_from_obj.t_mm,
                                              bounding_radius_mm_.at(originals[i].obj_id), k);
    const bool meets = std::isinf(own.radius) || std::isinf(other.radius) ||
                       (own.centre - other.centre).norm() < own.radius + other.radius + 20;
    if (meets) out.push_back(originals[i]);
  }
  return out;
}

LabelImage Dataset::render_window(const Intrinsics& k, const std::vector<GtInstance>& instances,
                                  const PixelRect& rect, const std::vector<uint8_t>* blocks) const {
  LabelPassOptions pass;
  pass.amodal = false;
  pass.only_blocks = blocks;
  return renderer_->render(window_camera(k, rect), instances, pass).labels;
}

void Dataset::render_sparse(const PixelRect& window, const cv::Rect& visible, const CropBox& box,
                            int m, uint64_t noise_seed, Frame* frame) const {
  const int w = window.width(), h = window.height();
  RDPN_CHECK(static_cast<int64_t>(w) * h < (int64_t{1} << 24)) << "window " << w << " x " << h;
  // The window pixels that the m x m warps read: the warp of the window's pixel numbers (1 + the
  // row-major index, exact in float; 0 where the crop reads outside the image).
  cv::Mat numbers(h, w, CV_32F);
  for (int i = 0; i < w * h; ++i) numbers.at<float>(i) = static_cast<float>(i + 1);
  const cv::Mat read = warp_nearest(numbers, crop_affine(box, m), m, frame->origin);
  // They and what the depth noise reads for those inside the noise region.
  const cv::Rect roi = noise_roi(visible - frame->origin, w, h);
  const Intrinsics window_k = window_camera(frame->k, window);
  const Intrinsics sub = roi_camera(window_k, roi);
  const DepthNoiseModel& model = random_poses_.depth_noise;
  const int per_row = trace_blocks_per_row({0, 0, w, h});
  std::vector<uint8_t> blocks(static_cast<size_t>(per_row) * trace_blocks_per_column({0, 0, w, h}));
  std::vector<cv::Point> noisy;  // window pixels of the noise region that are read
  std::vector<int> reads;        // pixels of the noise region whose clean depth the noise reads
  const auto mark = [&](int u, int v) { blocks[static_cast<size_t>(v / 4) * per_row + u / 4] = 1; };
  for (int i = 0; i < m * m; ++i) {
    const int number = static_cast<int>(read.at<float>(i));
    if (number == 0) continue;
    const cv::Point p((number - 1) % w, (number - 1) / w);
    mark(p.x, p.y);
    if (!roi.contains(p)) continue;
    noisy.push_back(p);
    depth_noise_reads(sub, model, noise_seed, p.x - roi.x, p.y - roi.y, reads);
  }
  for (const int r : reads) mark(roi.x + r % roi.width, roi.y + r / roi.width);
  LabelImage labels = render_window(frame->k, frame->gt, window, &blocks);
  set_frame_labels(labels, frame);
  // Exact depth, with the noise at the read pixels of the region.
  std::vector<float> clean(static_cast<size_t>(roi.area()), 0.f);
  for (const int r : reads) {
    const int u = roi.x + r % roi.width, v = roi.y + r / roi.width;
    clean[static_cast<size_t>(r)] = labels.depth_mm[static_cast<size_t>(v) * w + u];
  }
  frame->depth_mm = cv::Mat(h, w, CV_32F, labels.depth_mm.data()).clone();
  for (const cv::Point& p : noisy) {
    frame->depth_mm.at<float>(p) =
        depth_noise_at(clean, sub, model, noise_seed, p.x - roi.x, p.y - roi.y);
  }
}

Sample Dataset::random_pose_sample(size_t index, const SampleOptions& options, Rng& rng) const {
  RDPN_CHECK(renderer_ != nullptr) << "enable_random_poses() was not called";
  const InstanceRef& ref = instances_.at(index);
  const Scene& s = scene(ref);
  Frame frame;
  frame.k = s.camera.at(ref.im_id).intrinsics;
  const PixelRect image{0, 0, frame.k.width, frame.k.height};
  const std::vector<GtInstance>& originals = s.gt.at(ref.im_id);
  constexpr int target = 0;  // random_pose_instances puts the moved instance first
  const HeadRender render = random_poses_.render;
  // A rotation that leaves some of the object in view (the original translation nearly always
  // does; a few tries cover the rest).
  for (int attempt = 0;; ++attempt) {
    GtInstance instance = originals.at(ref.gt_index);
    instance.cam_from_obj.R = rng.rotation();
    instance.cam_from_obj.t_mm *= rng.uniform(0.8, 1.25);
    frame.gt = random_pose_instances(originals, ref.gt_index, instance, frame.k);
    // The visible box, found in the whole image or in the window where the object can be.
    const PixelRect first =
        render == HeadRender::kFrame
            ? image
            : packet_aligned(projected_box(frame.k, renderer_->mesh_box_of(ref.obj_id),
                                           instance.cam_from_obj, image),
                             image);
    const cv::Rect r = visible_box(renderer_->frame_scene(frame.gt), frame.k, first, target);
    if (r.empty() && attempt < 8) continue;
    if (r.empty())
      throw_input_error(s.paths.scene_gt().string(), "instance " + std::to_string(ref.gt_index),
                        "an object that stays in view at random rotations", "none in view");
    const uint64_t noise_seed = rng.next();
    const double bbox[4] = {double(r.x), double(r.y), double(r.width - 1), double(r.height - 1)};
    const CropBox box = crop_box_from_bbox(bbox, frame.k.width, frame.k.height, options.zoom, &rng);
    // The maps: the window that the crop and the depth noise read (or the whole image).
    const PixelRect window = render == HeadRender::kFrame
                                 ? image
                                 : packet_aligned(unite(crop_rect(box), noise_rect(r)), image);
    frame.origin = cv::Point(window.u0, window.v0);
    SampleOptions sample_options = options;
    if (render == HeadRender::kSparse) {
      RDPN_CHECK(!options.augment.enabled) << "sparse random-pose samples with augmentation";
      sample_options.head_inputs_only = true;
      render_sparse(window, r, box, options.input_size / 4, noise_seed, &frame);
    } else {
      const LabelImage labels = render_window(frame.k, frame.gt, window);
      set_frame_labels(labels, &frame);
      frame.depth_mm =
          depth_with_noise_around(labels, window_camera(frame.k, window), r - frame.origin,
                                  random_poses_.depth_noise, noise_seed);
    }
    frame.bgr = cv::Mat::zeros(window.height(), window.width(), CV_8UC3);
    const int row = table_.row(ref.obj_id);
    return make_sample_in_box(frame, target, box, table_.entries[row], row, sample_options, &rng);
  }
}

}  // namespace rdpn::train
