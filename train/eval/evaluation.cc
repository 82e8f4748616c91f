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
  const LabelRenderer renderer(db);

  // The split's images in (scene, image) order.
  std::map<int, SceneData> scenes;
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
  if (options.max_images > 0 && static_cast<int>(images.size()) > options.max_images)
    images.resize(options.max_images);
  result.images = static_cast<int>(images.size());
  if (!images.empty()) result.image_width = images.front().camera->intrinsics.width;

  // Detections by (scene, image).
  std::map<std::pair<int, int>, std::vector<report::Detection>> detections;
  if (!options.detections.empty())
    for (const auto& d :
         report::select_detections(report::read_detections(options.detections), options.top1))
      if (known.count(d.obj_id)) detections[{d.scene_id, d.im_id}].push_back(d);

  // Images drawn as overlays: evenly spread over the images.
  std::set<size_t> overlay_at;
  for (int i = 0; i < options.overlay_images && !images.empty(); ++i)
    overlay_at.insert(i * images.size() / std::min<size_t>(options.overlay_images, images.size()));

  std::optional<Progress> progress;
  if (options.progress) progress.emplace("eval", static_cast<long>(images.size()), "images");
  for (size_t image_index = 0; image_index < images.size(); ++image_index) {
    const ImageRef& ref = images[image_index];
    const RgbdImage image = read_bop_rgbd(ref.paths, ref.im_id, *ref.camera);
    const Intrinsics& k = image.k;

    // Targets of this image.
    std::vector<TargetEval> targets;
    for (size_t g = 0; g < ref.gt->size(); ++g) {
      const GtInstance& gt = (*ref.gt)[g];
      const GtInfo& info = (*ref.info)[g];
      if (!known.count(gt.obj_id) || info.visib_fract < options.visib_fract_min) continue;
      TargetEval t;
      t.scene_id = ref.scene_id;
      t.im_id = ref.im_id;
      t.gt_index = static_cast<int>(g);
      t.obj_id = gt.obj_id;
      t.visib_fract = info.visib_fract;
      t.gt = gt.cam_from_obj;
      targets.push_back(t);
    }

    // Requests: the targets' visible boxes, or this image's detections.
    std::vector<PoseRequest> requests;
    if (options.detections.empty()) {
      for (const TargetEval& t : targets) {
        const GtInfo& info = (*ref.info)[t.gt_index];
        PoseRequest r;
        r.obj_id = t.obj_id;
        for (int c = 0; c < 4; ++c) r.bbox_xywh[c] = info.bbox_visib[c];
        requests.push_back(r);
      }
    } else {
      const auto it = detections.find({ref.scene_id, ref.im_id});
      if (it != detections.end())
        for (const auto& d : it->second) requests.push_back({d.obj_id, d.bbox_xywh, d.score});
    }
    const std::vector<PoseResult> estimates = estimator.estimate(image, requests);
    double image_seconds = 0;
    for (const PoseResult& e : estimates) image_seconds += e.time_s;
    result.estimator_seconds += image_seconds;
    result.estimated_objects += static_cast<int>(estimates.size());
    for (const PoseResult& e : estimates)
      result.estimates.push_back(
          {ref.scene_id, ref.im_id, e.obj_id, e.score, e.cam_from_obj, image_seconds});

    // Assignment of estimates to targets.
    std::vector<int> estimate_of(targets.size(), -1);
    if (options.detections.empty()) {
      for (size_t i = 0; i < targets.size(); ++i) estimate_of[i] = static_cast<int>(i);
    } else {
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
    }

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
      fill_errors(t, e.cam_from_obj, m, k);
      if (options.vsd) {
        metrics::VsdOptions vsd_options;
        vsd_options.taus = result.vsd_taus;
        t.vsd = metrics::vsd(renderer, t.obj_id, e.cam_from_obj, t.gt, depth_test, k,
                             m.facts.diameter_mm, vsd_options);
      }
    }

    if (overlay_at.count(image_index)) {
      std::vector<report::OutlinePose> predicted, truth;
      for (size_t i = 0; i < targets.size(); ++i) {
        truth.push_back({targets[i].obj_id, targets[i].gt, cv::Scalar(255, 80, 0)});
        if (targets[i].found)
          predicted.push_back({targets[i].obj_id, targets[i].est, cv::Scalar(0, 220, 0)});
      }
      result.overlays.push_back(
          report::draw_prediction_overlay(image.bgr, renderer, k, predicted, truth));
      result.overlay_captions.push_back("scene " + std::to_string(ref.scene_id) + " image " +
                                        std::to_string(ref.im_id));
    }
    for (TargetEval& t : targets) result.targets.push_back(std::move(t));
    if (progress) progress->advance();
  }
  return result;
}

}  // namespace rdpn::train
