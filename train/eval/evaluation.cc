#include "train/eval/evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <tuple>

#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "render/util/error.h"
#include "render/util/progress.h"
#include "train/data/rgbd_io.h"
#include "train/metrics/pose_error.h"
#include "train/metrics/symmetry.h"
#include "train/metrics/vsd.h"
#include "train/report/detections.h"
#include "train/report/pose_overlay.h"

namespace rdpn::train {
namespace fs = std::filesystem;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

fs::path normalised_split(const fs::path& split) {
  fs::path dir = split.lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  return dir;
}

// Metric data of one object: points with their k-d tree, symmetries, facts.
struct ObjectMetricsData {
  std::unique_ptr<metrics::ModelPoints> points;
  std::vector<Pose> symmetries;
  ObjectFacts facts;
};

struct ImageRef {
  int scene_id = 0, im_id = 0;
  const ImageCamera* camera = nullptr;
  const std::vector<GtInstance>* gt = nullptr;
  const std::vector<GtInfo>* info = nullptr;
  ScenePaths paths;
};

struct SceneData {
  ScenePaths paths;
  SceneGt gt;
  SceneCamera camera;
  SceneGtInfo info;
};

void fill_errors(TargetEval& t, const Pose& est, const ObjectMetricsData& m, const Intrinsics& k) {
  t.found = true;
  t.est = est;
  t.add = m.points->add(est, t.gt);
  t.adds = m.points->adds(est, t.gt);
  t.add_or_adds = m.facts.symmetric ? t.adds : t.add;
  const auto add_or_adds = [&](const Pose& pose) {
    return m.facts.symmetric ? m.points->adds(pose, t.gt) : m.points->add(pose, t.gt);
  };
  t.add_or_adds_true_t = add_or_adds(Pose{est.R, t.gt.t_mm});
  t.add_or_adds_true_r = add_or_adds(Pose{t.gt.R, est.t_mm});
  t.re_deg = metrics::rotation_error_deg(est.R, t.gt.R);
  t.te_mm = metrics::translation_error_mm(est.t_mm, t.gt.t_mm);
  t.mssd = m.points->mssd(est, t.gt, m.symmetries);
  t.mspd = m.points->mspd(est, t.gt, m.symmetries, k);
}

void fill_missing(TargetEval& t, size_t taus) {
  t.found = false;
  t.add = t.adds = t.add_or_adds = t.re_deg = t.te_mm = t.mssd = t.mspd = kInf;
  t.add_or_adds_true_t = t.add_or_adds_true_r = kInf;
  t.vsd.assign(taus, 1.0);  // BOP: a missing estimate has VSD error 1 at every tau
}

// The metric data of every object of the estimator (its points, symmetries and facts, which also
// go to result.objects), from the models folder.
std::map<int, ObjectMetricsData> object_metrics(const ObjectDb& db, const PoseEstimator& estimator,
                                                const fs::path& models, EvalResult& result) {
  std::map<int, ObjectMetricsData> metric_data;
  for (const int obj_id : estimator.obj_ids()) {
    if (!db.contains(obj_id))
      throw_input_error(models.string(), "obj_id", "a model for every object of the estimator",
                        std::to_string(obj_id));
    const ObjectModel& model = db.at(obj_id);
    ObjectMetricsData& m = metric_data[obj_id];
    std::vector<Eigen::Vector3d> points;
    for (const auto& v : model.mesh.vertices_mm) points.push_back(v.cast<double>());
    m.points = std::make_unique<metrics::ModelPoints>(std::move(points));
    m.symmetries = metrics::symmetry_transforms(model.info);
    m.facts.diameter_mm = model.info.diameter_mm;
    m.facts.symmetric = metrics::is_symmetric(model.info);
    result.objects[obj_id] = m.facts;
  }
  return metric_data;
}

// The split's scenes (read once, kept in `scenes`) and its images in (scene, image) order.
std::vector<ImageRef> index_split(const fs::path& split_dir, std::map<int, SceneData>& scenes) {
  const std::vector<int> scene_ids = list_scene_ids(split_dir);
  if (scene_ids.empty())
    throw_input_error(split_dir.string(), "", "scene folders {scene_id:06d}", "none");
  std::vector<ImageRef> images;
  int width = 0, height = 0;  // of the split's images (every scene has the same size)
  for (const int scene_id : scene_ids) {
    SceneData& s = scenes[scene_id];
    s.paths.dir = split_dir / zero_padded6(scene_id);
    s.gt = read_scene_gt(s.paths.scene_gt());
    if (width == 0) std::tie(width, height) = split_image_size(split_dir, s.paths, s.gt);
    s.camera = read_scene_camera(s.paths.scene_camera(), width, height);
    s.info = read_scene_gt_info(s.paths.scene_gt_info());
    for (const auto& [im_id, gt] : s.gt) {
      if (!s.camera.count(im_id))
        throw_input_error(s.paths.scene_camera().string(), std::to_string(im_id), "an entry",
                          "none");
      const auto info = s.info.find(im_id);
      if (info == s.info.end() || info->second.size() != gt.size())
        throw_input_error(s.paths.scene_gt_info().string(), std::to_string(im_id),
                          std::to_string(gt.size()) + " instances as in scene_gt.json",
                          info == s.info.end() ? "none" : std::to_string(info->second.size()));
      images.push_back({scene_id, im_id, &s.camera.at(im_id), &gt, &info->second, s.paths});
    }
  }
  return images;
}

using DetectionsByImage = std::map<std::pair<int, int>, std::vector<report::Detection>>;

// The detections of known objects by (scene, image); empty without a detections file.
DetectionsByImage detections_by_image(const EvalOptions& options, const std::set<int>& known) {
  DetectionsByImage detections;
  if (options.detections.empty()) return detections;
  for (const auto& d :
       report::select_detections(report::read_detections(options.detections), options.top1))
    if (known.count(d.obj_id)) detections[{d.scene_id, d.im_id}].push_back(d);
  return detections;
}

// The instances of an image that are evaluated: known objects visible enough.
std::vector<TargetEval> image_targets(const ImageRef& ref, const std::set<int>& known,
                                      double visib_fract_min) {
  std::vector<TargetEval> targets;
  for (size_t g = 0; g < ref.gt->size(); ++g) {
    const GtInstance& gt = (*ref.gt)[g];
    const GtInfo& info = (*ref.info)[g];
    if (!known.count(gt.obj_id) || info.visib_fract < visib_fract_min) continue;
    TargetEval t;
    t.scene_id = ref.scene_id;
    t.im_id = ref.im_id;
    t.gt_index = static_cast<int>(g);
    t.obj_id = gt.obj_id;
    t.visib_fract = info.visib_fract;
    t.gt = gt.cam_from_obj;
    targets.push_back(t);
  }
  return targets;
}

// What the estimator is asked: the targets' visible boxes, or this image's detections.
std::vector<PoseRequest> pose_requests(const ImageRef& ref, const std::vector<TargetEval>& targets,
                                       const DetectionsByImage& detections, bool use_detections) {
  std::vector<PoseRequest> requests;
  if (!use_detections) {
    for (const TargetEval& t : targets) {
      const GtInfo& info = (*ref.info)[t.gt_index];
      PoseRequest r;
      r.obj_id = t.obj_id;
      for (int c = 0; c < 4; ++c) r.bbox_xywh[c] = info.bbox_visib[c];
      r.image_gt = ref.gt;
      r.gt_index = t.gt_index;
      requests.push_back(r);
    }
    return requests;
  }
  const auto it = detections.find({ref.scene_id, ref.im_id});
  if (it != detections.end())
    for (const auto& d : it->second) requests.push_back({d.obj_id, d.bbox_xywh, d.score});
  return requests;
}

// The estimate of each target (-1: none). Boxes of the targets: the i-th estimate. Detections:
// in decreasing score, each estimate takes the free target of its object with the lowest
// ADD(-S).
std::vector<int> assign_estimates(const std::vector<TargetEval>& targets,
                                  const std::vector<PoseResult>& estimates,
                                  const std::map<int, ObjectMetricsData>& metric_data,
                                  bool use_detections) {
  std::vector<int> estimate_of(targets.size(), -1);
  if (!use_detections) {
    for (size_t i = 0; i < targets.size(); ++i) estimate_of[i] = static_cast<int>(i);
    return estimate_of;
  }
  std::vector<size_t> order(estimates.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return estimates[a].score > estimates[b].score; });
  for (const size_t e : order) {
    const ObjectMetricsData& m = metric_data.at(estimates[e].obj_id);
    int best = -1;
    double best_error = kInf;
    for (size_t i = 0; i < targets.size(); ++i) {
      if (estimate_of[i] >= 0 || targets[i].obj_id != estimates[e].obj_id) continue;
      const Pose& est = estimates[e].cam_from_obj;
      const double error = m.facts.symmetric ? m.points->adds(est, targets[i].gt)
                                             : m.points->add(est, targets[i].gt);
      if (best < 0 || error < best_error) {
        best = static_cast<int>(i);
        best_error = error;
      }
    }
    if (best >= 0) estimate_of[best] = static_cast<int>(e);
  }
  return estimate_of;
}

// An overlay of the image: ground truth in blue, the estimates found in green.
void add_overlay(const ImageRef& ref, const RgbdImage& image, const LabelRenderer& renderer,
                 const std::vector<TargetEval>& targets, EvalResult& result) {
  std::vector<report::OutlinePose> predicted, truth;
  for (const TargetEval& t : targets) {
    truth.push_back({t.obj_id, t.gt, cv::Scalar(255, 80, 0)});
    if (t.found) predicted.push_back({t.obj_id, t.est, cv::Scalar(0, 220, 0)});
  }
  result.overlays.push_back(
      report::draw_prediction_overlay(image.bgr, renderer, image.k, predicted, truth));
  result.overlay_captions.push_back("scene " + std::to_string(ref.scene_id) + " image " +
                                    std::to_string(ref.im_id));
}

}  // namespace

EvalResult evaluate(PoseEstimator& estimator, const EvalOptions& options) {
  const fs::path split_dir = normalised_split(options.split);
  const fs::path models =
      options.models.empty() ? split_dir.parent_path() / "models" : options.models;
  EvalResult result;
  result.method = estimator.name();
  result.dataset = split_dir.parent_path().filename().string();
  result.split = split_dir.filename().string();
  for (int i = 1; i <= 10; ++i) result.vsd_taus.push_back(0.05 * i);  // BOP19, x diameter

  const ObjectDb db = ObjectDb::load(models);
  const std::set<int> known(estimator.obj_ids().begin(), estimator.obj_ids().end());
  const std::map<int, ObjectMetricsData> metric_data =
      object_metrics(db, estimator, models, result);
  const LabelRenderer renderer(db);

  std::map<int, SceneData> scenes;
  std::vector<ImageRef> images = index_split(split_dir, scenes);
  if (options.max_images > 0 && static_cast<int>(images.size()) > options.max_images)
    images.resize(options.max_images);
  result.images = static_cast<int>(images.size());
  if (!images.empty()) result.image_width = images.front().camera->intrinsics.width;
  const bool use_detections = !options.detections.empty();
  const DetectionsByImage detections = detections_by_image(options, known);

  // Images drawn as overlays: evenly spread over the images.
  std::set<size_t> overlay_at;
  for (int i = 0; i < options.overlay_images && !images.empty(); ++i)
    overlay_at.insert(i * images.size() / std::min<size_t>(options.overlay_images, images.size()));

  std::optional<Progress> progress;
  if (options.progress) progress.emplace("eval", static_cast<long>(images.size()), "images");
  for (size_t image_index = 0; image_index < images.size(); ++image_index) {
    const ImageRef& ref = images[image_index];
    const RgbdImage image = read_bop_rgbd(ref.paths, ref.im_id, *ref.camera);
    std::vector<TargetEval> targets = image_targets(ref, known, options.visib_fract_min);
    const std::vector<PoseResult> estimates =
        estimator.estimate(image, pose_requests(ref, targets, detections, use_detections));
    double image_seconds = 0;
    for (const PoseResult& e : estimates) image_seconds += e.time_s;
    result.estimator_seconds += image_seconds;
    result.estimated_objects += static_cast<int>(estimates.size());
    for (const PoseResult& e : estimates)
      result.estimates.push_back(
          {ref.scene_id, ref.im_id, e.obj_id, e.score, e.cam_from_obj, image_seconds});

    const std::vector<int> estimate_of =
        assign_estimates(targets, estimates, metric_data, use_detections);
    std::vector<float> depth_test(image.depth_mm.begin<float>(), image.depth_mm.end<float>());
    for (size_t i = 0; i < targets.size(); ++i) {
      TargetEval& t = targets[i];
      if (estimate_of[i] < 0) {
        fill_missing(t, options.vsd ? result.vsd_taus.size() : 0);
        continue;
      }
      const PoseResult& e = estimates[estimate_of[i]];
      const ObjectMetricsData& m = metric_data.at(t.obj_id);
      t.score = e.score;
      fill_errors(t, e.cam_from_obj, m, image.k);
      if (options.vsd) {
        metrics::VsdOptions vsd_options;
        vsd_options.taus = result.vsd_taus;
        t.vsd = metrics::vsd(renderer, t.obj_id, e.cam_from_obj, t.gt, depth_test, image.k,
                             m.facts.diameter_mm, vsd_options);
      }
    }
    if (overlay_at.count(image_index)) add_overlay(ref, image, renderer, targets, result);
    for (TargetEval& t : targets) result.targets.push_back(std::move(t));
    if (progress) progress->advance();
  }
  return result;
}

}  // namespace rdpn::train
