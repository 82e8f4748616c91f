// The labels job (dataset_labels.h): reading and checking a split, each scene's state (fresh, in
// progress, complete, conflicting), and the resumable run, parallel over images.
#include "render/dataset/dataset_labels.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <set>
#include <system_error>

#include "render/io/codec/png_gray.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/object_pool.h"
#include "render/util/parallel_jobs.h"
#include "render/util/progress.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

constexpr const char* kMarker = ".rdpn-labels-partial";

std::string describe_count(size_t count, const char* what) {
  return std::to_string(count) + " " + what + (count == 1 ? "" : "s");
}

/// Names of the regular files in `dir` (empty when it does not exist).
std::set<std::string> list_names(const fs::path& dir) {
  std::set<std::string> names;
  std::error_code error;
  if (!fs::is_directory(dir, error)) return names;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    names.insert(entry.path().filename().string());
  }
  return names;
}

void remove_stale_temporaries(const fs::path& dir) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) return;
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    if (entry.path().filename().string().rfind(".tmp-", 0) == 0) stale.push_back(entry.path());
  }
  for (const fs::path& file : stale) fs::remove(file, error);
}

/// The working memory of one image of a run.
struct ImageBuffers {
  RenderedFrame frame;                // the label pass (kOpenCv)
  RenderedFrame sampled;              // the BOP files' pass under PixelConvention::kBopToolkit
  std::vector<cv::Mat> visible;       // mask_visib
  std::vector<cv::Rect> visible_box;  // per visible mask: where it may be non-zero
  std::vector<float> measured;        // the depth bop19 compares with, mm
  GrayPng depth_png;                  // the depth PNG's decoding buffers
  std::vector<uint8_t> depth_region;  // label version 3: where the file keeps the depth
};

void write_marker(const fs::path& file) {
  write_file_atomic(file,
                    "rdpn-render labels is writing this scene; a re-run resumes it. Remove this "
                    "file only with the scene's label files.\n");
}

}  // namespace

struct DatasetLabeler::Scene {
  enum class State { kFresh, kInProgress, kComplete, kConflict };
  int scene_id = 0;
  ScenePaths paths;
  SceneGt gt;
  SceneCamera cameras;
  int width = 0, height = 0;
  std::vector<int> im_ids;         // sorted
  std::vector<char> has_depth;     // per im_ids entry: depth/{im_id}.png exists
  std::vector<char> label_exists;  // per im_ids entry: labels/{im_id}.exr exists
  State state = State::kFresh;
  bool write = false;                      // this run writes the scene
  std::vector<std::vector<GtInfo>> infos;  // per im_ids entry
  std::atomic<int> remaining{0};

  fs::path marker() const { return paths.dir / kMarker; }
};

namespace {

/// The size of the scene's images: its first rgb/, gray/ or depth/ image, else camera.json.
void find_image_size(const fs::path& dataset_dir, const ScenePaths& paths, int first_im_id,
                     int& width, int& height) {
  const std::string stem = zero_padded6(first_im_id);
  for (const char* folder : {"rgb", "gray", "depth"}) {
    for (const char* ext : {".png", ".jpg", ".jpeg", ".tif"}) {
      const fs::path file = paths.dir / folder / (stem + ext);
      std::error_code error;
      if (!fs::is_regular_file(file, error)) continue;
      const cv::Mat image = read_image(file);
      width = image.cols;
      height = image.rows;
      return;
    }
  }
  const fs::path camera_file = dataset_dir / "camera.json";
  std::error_code error;
  if (fs::is_regular_file(camera_file, error)) {
    const ImageCamera camera = read_camera_json(camera_file);
    width = camera.intrinsics.width;
    height = camera.intrinsics.height;
    return;
  }
  throw_input_error(paths.dir.string(), "image size",
                    "an image rgb/" + stem + ".png|jpg, gray/" + stem + ".png|jpg or depth/" +
                        stem + ".png, or " + camera_file.string(),
                    "none of them");
}

std::string known_ids(const ObjectDb& db) {
  std::string text;
  for (int id : db.ids()) text += (text.empty() ? "" : ", ") + std::to_string(id);
  return text;
}

}  // namespace

DatasetLabeler::DatasetLabeler(LabelsDatasetOptions options) : options_(std::move(options)) {
  if (options_.models_dir.empty()) options_.models_dir = options_.dataset_dir / "models";
  if (!(options_.visib_delta_mm >= 0) || !std::isfinite(options_.visib_delta_mm)) {
    throw_input_error("visibility delta", "", "a finite number of mm >= 0",
                      std::to_string(options_.visib_delta_mm));
  }
  const fs::path split_dir = options_.dataset_dir / options_.split;
  std::error_code error;
  if (!fs::is_directory(options_.dataset_dir, error)) {
    throw_input_error(options_.dataset_dir.string(), "", "a BOP dataset folder", "no such folder");
  }
  if (!fs::is_directory(split_dir, error)) {
    throw_input_error(split_dir.string(), "", "the split folder (DATASET/SPLIT)", "no such folder");
  }
  const std::vector<int> scene_ids = list_scene_ids(split_dir);
  if (scene_ids.empty()) {
    throw_input_error(split_dir.string(), "", "scene folders named by six digits (000000, ...)",
                      "none");
  }
  // One labels run per split at a time, from before it looks at what exists until it is done.
  const fs::path lock_file = labels_lock_file(split_dir);
  std::optional<FileLock> taken = FileLock::try_lock(lock_file);
  if (!taken) {
    throw_input_error(split_dir.string(), "",
                      "a split that no other `rdpn-render labels` run is writing",
                      "it is being written by " + FileLock::holder(lock_file) + " (it holds " +
                          lock_file.filename().string() + "); run again when it is done");
  }
  lock_.emplace(std::move(*taken));

  // Scene files first (cheap), then the models.
  for (int scene_id : scene_ids) {
    auto scene = std::make_unique<Scene>();
    scene->scene_id = scene_id;
    scene->paths.dir = split_dir / zero_padded6(scene_id);
    for (const fs::path& file : {scene->paths.scene_gt(), scene->paths.scene_camera()}) {
      if (!fs::is_regular_file(file, error)) {
        throw_input_error(file.string(), "",
                          file.filename() == "scene_gt.json"
                              ? "the scene's ground truth (BOP scene_gt.json)"
                              : "the scene's cameras (BOP scene_camera.json: cam_K, depth_scale)",
                          "no such file");
      }
    }
    scene->gt = read_scene_gt(scene->paths.scene_gt());
    for (const auto& item : scene->gt) scene->im_ids.push_back(item.first);
    if (!scene->im_ids.empty()) {
      find_image_size(options_.dataset_dir, scene->paths, scene->im_ids.front(), scene->width,
                      scene->height);
    }
    scene->cameras = read_scene_camera(scene->paths.scene_camera(), scene->width, scene->height);
    for (int im_id : scene->im_ids) {
      if (!scene->cameras.count(im_id)) {
        throw_input_error(scene->paths.scene_camera().string(), "im_id " + std::to_string(im_id),
                          "an entry for every im_id of scene_gt.json", "none");
      }
    }
    scenes_.push_back(std::move(scene));
  }

  db_ = std::make_unique<ObjectDb>(ObjectDb::load(options_.models_dir, options_.anchors_k));
  for (const auto& scene : scenes_) {
    for (const auto& [im_id, instances] : scene->gt) {
      for (size_t i = 0; i < instances.size(); ++i) {
        if (db_->contains(instances[i].obj_id)) continue;
        throw_input_error(
            scene->paths.scene_gt().string() + ": im_id " + std::to_string(im_id) + ", instance " +
                std::to_string(i),
            "obj_id", "an object of " + options_.models_dir.string() + " (" + known_ids(*db_) + ")",
            std::to_string(instances[i].obj_id));
      }
    }
  }

  // What exists already.
  std::vector<std::string> conflicts;
  for (const auto& scene : scenes_) {
    const std::set<std::string> masks = list_names(scene->paths.dir / "mask");
    const std::set<std::string> visib = list_names(scene->paths.dir / "mask_visib");
    const std::set<std::string> labels = list_names(scene->paths.dir / "labels");
    const std::set<std::string> depths = list_names(scene->paths.dir / "depth");
    size_t mask_count = 0, visib_count = 0, label_count = 0;
    std::string example;
    for (int im_id : scene->im_ids) {
      const std::string stem = zero_padded6(im_id);
      const bool label = labels.count(stem + ".exr") != 0;
      scene->label_exists.push_back(label);
      scene->has_depth.push_back(depths.count(stem + ".png") != 0);
      label_count += label;
      if (label && example.empty()) example = "labels/" + stem + ".exr";
      for (size_t gt_id = 0; gt_id < scene->gt.at(im_id).size(); ++gt_id) {
        const std::string name = stem + "_" + zero_padded6(static_cast<int>(gt_id)) + ".png";
        if (masks.count(name)) {
          ++mask_count;
          if (example.empty()) example = "mask/" + name;
        }
        if (visib.count(name)) {
          ++visib_count;
          if (example.empty()) example = "mask_visib/" + name;
        }
      }
    }
    const bool gt_info = fs::exists(scene->paths.scene_gt_info(), error);
    using State = Scene::State;
    if (fs::exists(scene->marker(), error)) {
      scene->state = State::kInProgress;
    } else if (gt_info && label_count == scene->im_ids.size()) {
      scene->state = State::kComplete;
    } else if (!gt_info && mask_count + visib_count + label_count == 0) {
      scene->state = State::kFresh;
    } else {
      scene->state = State::kConflict;
      std::string found = zero_padded6(scene->scene_id) + "/: ";
      std::vector<std::string> parts;
      if (gt_info) parts.push_back("scene_gt_info.json");
      if (mask_count) parts.push_back("mask/ (" + describe_count(mask_count, "file") + ")");
      if (visib_count) parts.push_back("mask_visib/ (" + describe_count(visib_count, "file") + ")");
      if (label_count) parts.push_back("labels/ (" + describe_count(label_count, "file") + ")");
      for (size_t p = 0; p < parts.size(); ++p) found += (p ? ", " : "") + parts[p];
      if (!example.empty()) found += ", e.g. " + example;
      conflicts.push_back(found);
    }
    scene->write =
        scene->state == State::kFresh || scene->state == State::kInProgress || options_.overwrite;
  }
  if (!conflicts.empty() && !options_.overwrite) {
    std::string found;
    const size_t shown = std::min<size_t>(conflicts.size(), 5);
    for (size_t i = 0; i < shown; ++i) found += (i ? "; " : "") + conflicts[i];
    if (conflicts.size() > shown) {
      found += "; and " + describe_count(conflicts.size() - shown, "more scene");
    }
    throw_input_error(split_dir.string(), "existing files",
                      "no mask/, mask_visib/, labels/ or scene_gt_info.json files where labels "
                      "writes (complete scenes are skipped, interrupted runs resume; pass "
                      "--overwrite to replace them); nothing was written",
                      found);
  }
}

DatasetLabeler::~DatasetLabeler() = default;

int64_t DatasetLabeler::image_count() const {
  int64_t count = 0;
  for (const auto& scene : scenes_) count += static_cast<int64_t>(scene->im_ids.size());
  return count;
}

LabelsRunSummary DatasetLabeler::run(Progress* progress) {
  RDPN_CHECK(!ran_) << "DatasetLabeler::run called twice";
  ran_ = true;
  LabelsRunSummary summary;
  summary.scenes = static_cast<int>(scenes_.size());
  summary.images_total = image_count();
  const LabelRenderer renderer(*db_);

  // Prepare the scenes to write (serially): folders, markers, old label files under --overwrite.
  struct Job {
    Scene* scene;
    size_t slot;
    bool write;
  };
  std::vector<Job> jobs;
  for (const auto& owned : scenes_) {
    Scene& scene = *owned;
    const std::string name = zero_padded6(scene.scene_id);
    if (!scene.write) {
      ++summary.scenes_skipped;
      summary.notes.push_back("scene " + name + ": complete (scene_gt_info.json and " +
                              describe_count(scene.im_ids.size(), "label file") +
                              " exist), skipped");
      if (progress) progress->advance(static_cast<long>(scene.im_ids.size()));
      continue;
    }
    ++summary.scenes_written;
    const bool resume = scene.state == Scene::State::kInProgress && !options_.overwrite;
    for (const char* sub : {"mask", "mask_visib", "labels"}) {
      ensure_writable_directory(scene.paths.dir / sub);
      if (scene.state == Scene::State::kInProgress) remove_stale_temporaries(scene.paths.dir / sub);
    }
    if (!resume && scene.state != Scene::State::kFresh) {
      // --overwrite: old label files go first, so an interrupted run resumes only new ones.
      for (size_t slot = 0; slot < scene.im_ids.size(); ++slot) {
        std::error_code ignored;
        fs::remove(scene.paths.labels(scene.im_ids[slot]), ignored);
        scene.label_exists[slot] = false;
      }
    }
    write_marker(scene.marker());
    int64_t complete = 0;
    for (size_t slot = 0; slot < scene.im_ids.size(); ++slot) {
      const bool write = !(resume && scene.label_exists[slot]);
      complete += !write;
      jobs.push_back({&scene, slot, write});
    }
    if (resume) {
      ++summary.scenes_resumed;
      summary.images_resumed += complete;
      summary.notes.push_back("scene " + name + ": resumed, " + std::to_string(complete) + " of " +
                              std::to_string(scene.im_ids.size()) + " images were complete");
    }
    scene.infos.assign(scene.im_ids.size(), {});
    scene.remaining = static_cast<int>(scene.im_ids.size());
  }

  std::atomic<int64_t> bop19{0}, partition{0};
  auto finish_scene = [&](Scene& scene) {
    SceneGtInfo info;
    for (size_t slot = 0; slot < scene.im_ids.size(); ++slot) {
      info[scene.im_ids[slot]] = scene.infos[slot];
    }
    write_scene_gt_info(scene.paths.scene_gt_info(), info);
    std::error_code ignored;
    fs::remove(scene.marker(), ignored);
  };
  // Scenes without images are finished at once.
  for (const auto& owned : scenes_) {
    if (owned->write && owned->im_ids.empty()) finish_scene(*owned);
  }

  // Per-image working memory, handed from finished images to later ones: allocating it afresh
  // for every image costs about as much as rendering it. Images take a set each (TBB may run
  // another image on a thread that waits inside one), so nothing is shared.
  ObjectPool<ImageBuffers> buffers;
  // Without TBB's cancellation (parallel_jobs.h): a failed image must not cut short the images
  // being written beside it (their label files, written last, would mark them complete).
  run_parallel_jobs(jobs.size(), [&](size_t j) {
    const Job& job = jobs[j];
    Scene& scene = *job.scene;
    const int im_id = scene.im_ids[job.slot];
    const ImageCamera& camera = scene.cameras.at(im_id);
    const std::vector<GtInstance>& instances = scene.gt.at(im_id);
    const int count = static_cast<int>(instances.size());
    std::unique_ptr<ImageBuffers> owned = buffers.take();
    RenderedFrame& frame = owned->frame;
    renderer.render_into(camera.intrinsics, instances, {}, {}, frame);
    // The pass behind mask/, mask_visib/ and scene_gt_info.json.
    const RenderedFrame& bop = bop_label_pass(renderer, camera.intrinsics, instances, {},
                                              options_.bop_pixels, frame, owned->sampled);

    const bool has_depth = scene.has_depth[job.slot];
    std::vector<float>& measured = owned->measured;
    if (has_depth) {
      read_measured_depth(scene.paths.depth(im_id), camera.depth_scale, scene.width, scene.height,
                          measured, owned->depth_png);
    } else if (options_.visibility == VisibilityMode::kBop19) {
      depth_as_read_back(bop.labels.depth_mm, camera.depth_scale, measured);
    }
    std::vector<cv::Mat>& visible = owned->visible;
    std::vector<cv::Rect>& visible_box = owned->visible_box;
    clear_masks(visible, visible_box, static_cast<size_t>(count), bop.labels.height,
                bop.labels.width);
    if (options_.visibility == VisibilityMode::kBop19) {
      bop19_into_zeros(renderer, camera.intrinsics, instances, bop, measured,
                       options_.visib_delta_mm, visible, options_.bop_pixels);
    } else {
      partition_into_zeros(bop.labels, bop.extent, count, visible);
    }
    // Both masks of an instance are 0 outside its silhouette's box in the image.
    visible_box.resize(static_cast<size_t>(count));
    for (int i = 0; i < count; ++i) {
      visible_box[i] = to_cv_rect(in_image_box(bop.amodal[i], bop.labels.width, bop.labels.height));
    }
    // px_count_valid: the depth PNG's pixels > 0, the rendered depth's without one.
    scene.infos[job.slot] = frame_gt_info(bop, visible, has_depth ? measured : bop.labels.depth_mm);

    if (job.write) {
      tbb::parallel_for(0, count, [&](int gt_id) {
        write_mask_png(scene.paths.mask(im_id, gt_id), bop.amodal[gt_id].mask, visible_box[gt_id]);
        write_mask_png(scene.paths.mask_visib(im_id, gt_id), visible[gt_id], visible_box[gt_id]);
      });
      // Last: the image is complete.
      if (stores_silhouette_depth(options_.label_format)) {
        silhouette_union(frame.amodal, frame.labels.width, frame.labels.height,
                         owned->depth_region);
      }
      write_label_exr(scene.paths.labels(im_id), frame.labels, frame.extent, options_.label_format,
                      options_.label_compression, owned->depth_region,
                      label_geometry(camera.intrinsics, instances));
      (options_.visibility == VisibilityMode::kBop19 ? bop19 : partition).fetch_add(1);
    }
    buffers.give(std::move(owned));
    if (--scene.remaining == 0) finish_scene(scene);
    if (progress) progress->advance();
  });

  for (const Job& job : jobs) summary.images_written += job.write;
  summary.images_bop19 = bop19;
  summary.images_partition = partition;
  return summary;
}

fs::path labels_lock_file(const fs::path& split_dir) {
  return split_dir / ".lock-labels";
}

LabelsRunSummary label_dataset(const LabelsDatasetOptions& options, Progress* progress) {
  DatasetLabeler labeler(options);
  return labeler.run(progress);
}

}  // namespace rdpn
