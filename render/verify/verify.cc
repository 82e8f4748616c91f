// The verifier's driver (verify.h): loading a split (models, scenes, cameras), reading and
// rendering one image, and running the checks of label_checks.h over every image in parallel.

#include "render/verify/verify.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <optional>

#include "render/dataset/measured_depth.h"
#include "render/dataset/visibility_masks.h"
#include "render/io/image_io.h"
#include "render/util/error.h"
#include "render/verify/label_checks.h"

namespace rdpn {
namespace fs = std::filesystem;

struct DatasetVerifier::Scene {
  int scene_id = 0;
  ScenePaths paths;
  SceneGt gt;
  SceneCamera cameras;
  SceneGtInfo gt_info;
  bool has_gt_info = false;
};

DatasetVerifier::~DatasetVerifier() = default;

DatasetVerifier::DatasetVerifier(VerifyOptions options) : options_(std::move(options)) {
  const VerifyOptions& o = options_;
  if (o.split.empty()) throw_input_error("verify", "split", "a split name", "empty");
  const fs::path models_dir = o.models_dir.empty() ? o.dataset_dir / "models" : o.models_dir;
  if (!fs::is_directory(models_dir)) {
    throw_input_error(models_dir.string(), "", "a BOP models folder (models_info.json, PLYs)",
                      "no such folder");
  }
  anchors_from_file_ = fs::exists(models_dir / "anchors.json");
  db_ = std::make_unique<ObjectDb>(ObjectDb::load(models_dir, o.default_anchors));
  renderer_ = std::make_unique<LabelRenderer>(*db_);

  const fs::path split_dir = o.dataset_dir / o.split;
  const fs::path camera_file = o.dataset_dir / "camera.json";
  std::optional<ImageCamera> dataset_camera;
  if (fs::exists(camera_file)) dataset_camera = read_camera_json(camera_file);
  for (const int scene_id : list_scene_ids(split_dir)) {
    if (scene_id < o.scene_first || scene_id > o.scene_last) continue;
    Scene scene;
    scene.scene_id = scene_id;
    scene.paths.dir = split_dir / zero_padded6(scene_id);
    scene.gt = read_scene_gt(scene.paths.scene_gt());
    int width = 0, height = 0;
    if (dataset_camera) {
      width = dataset_camera->intrinsics.width;
      height = dataset_camera->intrinsics.height;
    } else if (!scene.gt.empty()) {
      // No camera.json: the image size is that of the first depth image.
      const cv::Mat depth = read_image(scene.paths.depth(scene.gt.begin()->first));
      width = depth.cols;
      height = depth.rows;
    }
    scene.cameras = read_scene_camera(scene.paths.scene_camera(), width, height);
    for (const auto& [im_id, instances] : scene.gt) {
      if (!scene.cameras.count(im_id)) {
        throw_input_error(scene.paths.scene_camera().string(), "im_id " + std::to_string(im_id),
                          "an entry for every image of scene_gt.json", "missing");
      }
      for (size_t g = 0; g < instances.size(); ++g) {
        if (!db_->contains(instances[g].obj_id)) {
          throw_input_error(
              scene.paths.scene_gt().string(),
              "im_id " + std::to_string(im_id) + ", instance " + std::to_string(g) + ": obj_id",
              "an object of " + models_dir.string(), std::to_string(instances[g].obj_id));
        }
      }
    }
    scene.has_gt_info = fs::exists(scene.paths.scene_gt_info());
    if (scene.has_gt_info) scene.gt_info = read_scene_gt_info(scene.paths.scene_gt_info());
    scenes_.push_back(std::move(scene));
  }
  if (scenes_.empty()) {
    throw_input_error(split_dir.string(), "", "at least one scene folder (six digits)",
                      o.scene_first == 0 && o.scene_last == std::numeric_limits<int>::max()
                          ? "none"
                          : "none in scenes " + std::to_string(o.scene_first) + ":" +
                                std::to_string(o.scene_last));
  }
}

const DatasetVerifier::Scene& DatasetVerifier::scene(int scene_id) const {
  for (const Scene& s : scenes_) {
    if (s.scene_id == scene_id) return s;
  }
  throw_input_error(options_.dataset_dir.string(), "scene " + std::to_string(scene_id),
                    "a verified scene", "not in the selected scenes");
}

namespace {

cv::Mat read_mask(const fs::path& file, int width, int height) {
  cv::Mat mask = read_image(file);
  if (mask.type() != CV_8UC1 || mask.cols != width || mask.rows != height) {
    throw_input_error(
        file.string(), "",
        "a single-channel 8-bit mask of " + std::to_string(width) + " x " + std::to_string(height),
        std::to_string(mask.cols) + " x " + std::to_string(mask.rows) + ", " +
            std::to_string(mask.channels()) + " channel(s), depth " + std::to_string(mask.depth()));
  }
  return mask;
}

/// Pixels where two sets of masks differ, summed over the instances.
int64_t differing_pixels(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b) {
  int64_t count = 0;
  for (size_t g = 0; g < a.size(); ++g) {
    cv::Mat differ;
    cv::compare(a[g], b[g], differ, cv::CMP_NE);
    count += cv::countNonZero(differ);
  }
  return count;
}

/// f.bop_amodal, f.bop_visib and f.visib_depth: what mask/ and mask_visib/ of the image must be
/// under the options' pixel convention and visibility rule. bop19 is tried against the depth the
/// image was rendered with (the label file's, as its PNG reads back: what `scenes` compares with)
/// and against the depth PNG (what `labels` compares with); the one the files follow is kept (the
/// nearer one when neither is).
void expect_bop_masks(const LabelRenderer& renderer, const VerifyOptions& o, VerifyFrame& f) {
  const Intrinsics& K = f.camera.intrinsics;
  RenderedFrame sampled;
  const RenderedFrame& bop =
      bop_label_pass(renderer, K, f.gt, {}, o.bop_pixels, f.rendered, sampled);
  f.bop_amodal = bop.amodal;
  if (o.visibility == VisibilityMode::kPartition) {
    LabelImage reference;  // the instance map with what hides the GT objects (check 6a's)
    reference.width = K.width;
    reference.height = K.height;
    reference.instance =
        o.bop_pixels == PixelConvention::kOpenCv ? f.reference_instance : bop.labels.instance;
    f.bop_visib = partition_masks(reference, static_cast<int>(f.gt.size()));
    return;
  }
  std::vector<float> rendered_depth;
  depth_as_read_back(f.stored.depth_mm, f.camera.depth_scale, rendered_depth);
  f.bop_visib =
      bop19_visible_masks(renderer, K, f.gt, bop, rendered_depth, o.visib_delta_mm, o.bop_pixels);
  f.visib_depth = "rendered depth";
  const int64_t rendered_differ = differing_pixels(f.bop_visib, f.mask_visib);
  if (rendered_differ == 0) return;
  std::vector<cv::Mat> png_visib =
      bop19_visible_masks(renderer, K, f.gt, bop, f.depth_png_mm, o.visib_delta_mm, o.bop_pixels);
  if (differing_pixels(png_visib, f.mask_visib) < rendered_differ) {
    f.bop_visib = std::move(png_visib);
    f.visib_depth = "depth PNG";
  }
}

}  // namespace

VerifyFrame DatasetVerifier::load_frame(int scene_id, int im_id) const {
  const Scene& sc = scene(scene_id);
  const auto gt = sc.gt.find(im_id);
  if (gt == sc.gt.end()) {
    throw_input_error(sc.paths.scene_gt().string(), "im_id " + std::to_string(im_id),
                      "an image of the scene", "missing");
  }
  VerifyFrame f;
  f.scene_id = scene_id;
  f.im_id = im_id;
  f.camera = sc.cameras.at(im_id);
  f.gt = gt->second;
  const auto info = sc.gt_info.find(im_id);
  f.has_gt_info = info != sc.gt_info.end();
  if (f.has_gt_info) f.gt_info = info->second;
  const int width = f.camera.intrinsics.width, height = f.camera.intrinsics.height;
  // A version-2 file's residuals come from its obj and region maps and the objects' anchors.
  f.stored = read_label_exr(sc.paths.labels(im_id), width, height, instance_anchors(*db_, f.gt));
  // As bop_toolkit reads it (float32 arithmetic): what the bop19 rule of check 4a compares with.
  f.depth_png_mm = read_measured_depth(sc.paths.depth(im_id), f.camera.depth_scale, width, height);
  for (size_t g = 0; g < f.gt.size(); ++g) {
    f.mask.push_back(read_mask(sc.paths.mask(im_id, static_cast<int>(g)), width, height));
    f.mask_visib.push_back(
        read_mask(sc.paths.mask_visib(im_id, static_cast<int>(g)), width, height));
  }
  for (const char* ext : {".png", ".jpg"}) {
    if (fs::exists(sc.paths.rgb(im_id, ext))) {
      f.rgb = read_image(sc.paths.rgb(im_id, ext));
      break;
    }
  }
  f.rendered = renderer_->render(f.camera.intrinsics, f.gt);
  // Pixels the stored labels call background at a depth nearer than the rendered object are
  // hidden by geometry outside the ground truth (a floor, distractors).
  f.reference_instance = f.rendered.labels.instance;
  for (size_t i = 0; i < f.reference_instance.size(); ++i) {
    if (f.reference_instance[i] != 0 && f.stored.instance[i] == 0 && f.stored.depth_mm[i] > 0 &&
        f.stored.depth_mm[i] < f.rendered.labels.depth_mm[i] - options_.occluder_margin_mm) {
      f.reference_instance[i] = 0;
    }
  }
  expect_bop_masks(*renderer_, options_, f);
  std::vector<RayHit>().swap(f.rendered.hits);  // not needed by the checks: free 20 B a pixel
  return f;
}

VerifyResult DatasetVerifier::run() const {
  const auto start = std::chrono::steady_clock::now();
  VerifyResult result;
  result.rows = empty_check_rows(options_);
  result.scenes = static_cast<int>(scenes_.size());
  result.anchors_from_file = anchors_from_file_;
  if (!db_->objects().empty()) result.anchors_k = db_->objects().begin()->second.anchors.size();
  check_anchors(*db_, options_, result.rows);

  struct Item {
    int scene_id, im_id;
    Tallies tallies;
    int64_t instances = 0, labelled = 0;
    std::optional<std::string> error;
  };
  std::vector<Item> items;
  for (const Scene& s : scenes_) {
    for (const auto& entry : s.gt) items.push_back({s.scene_id, entry.first, {}, 0, 0, {}});
  }
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, items.size(), 1), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i != range.end(); ++i) {
          Item& item = items[i];
          try {
            const VerifyFrame f = load_frame(item.scene_id, item.im_id);
            item.tallies = check_frame(f, *db_, options_);
            item.instances = static_cast<int64_t>(f.gt.size());
            item.labelled = std::count_if(f.stored.instance.begin(), f.stored.instance.end(),
                                          [](uint32_t id) { return id != 0; });
          } catch (const Error& error) {
            item.error = error.what();
          }
        }
      });
  for (const Item& item : items) {
    if (item.error) throw Error(*item.error);  // the first unusable image, in image order
    merge_tallies(item.tallies, result.rows, options_.max_examples);
    int failed = 0;
    for (const Tally& t : item.tallies) failed += t.failures > 0;
    result.images.push_back({item.scene_id, item.im_id, failed});
    result.instances += item.instances;
    result.labelled_pixels += item.labelled;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

VerifyResult verify_dataset(const VerifyOptions& options) {
  return DatasetVerifier(options).run();
}

}  // namespace rdpn
