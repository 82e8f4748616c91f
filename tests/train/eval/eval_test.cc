// Evaluation and inference end to end on the tiny split of test_data.h: an oracle estimator
// (the ground truth, optionally moved) through evaluate(), the baseline, detections with missing
// objects, the written report, and `rdpn-train eval` / `infer` with a tiny trained checkpoint.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "render/io/bop_io.h"
#include "tests/train/test_data.h"
#include "train/data/pose_encoding.h"
#include "train/estimate/baseline_estimator.h"
#include "train/estimate/network_estimator.h"
#include "train/eval/eval_report.h"
#include "train/eval/evaluation.h"
#include "train/eval/infer.h"
#include "train/metrics/pose_error.h"
#include "train/metrics/symmetry.h"
#include "train/report/bop_results.h"
#include "train/training/checkpoint.h"
#include "train/training/dataset.h"
#include "train/training/trainer.h"

namespace rdpn::train {
namespace {
namespace fs = std::filesystem;

// Returns the ground-truth pose of the instance whose visible box is the request's (the tiny
// split has each object once per image), moved by `offset_mm` in the camera frame.
class OracleEstimator : public PoseEstimator {
 public:
  OracleEstimator(const fs::path& split, Eigen::Vector3d offset_mm) : offset_(offset_mm) {
    for (const int scene_id : list_scene_ids(split)) {
      ScenePaths p;
      p.dir = split / zero_padded6(scene_id);
      const SceneGt gt = read_scene_gt(p.scene_gt());
      const SceneGtInfo info = read_scene_gt_info(p.scene_gt_info());
      for (const auto& [im_id, instances] : gt)
        for (size_t g = 0; g < instances.size(); ++g) {
          poses_[key(instances[g].obj_id, info.at(im_id)[g].bbox_visib)] =
              instances[g].cam_from_obj;
          ids_.insert(instances[g].obj_id);
        }
    }
    obj_ids_.assign(ids_.begin(), ids_.end());
  }
  std::vector<PoseResult> estimate(const RgbdImage&,
                                   const std::vector<PoseRequest>& requests) override {
    std::vector<PoseResult> out;
    for (const auto& r : requests) {
      std::array<int, 4> box;
      for (int c = 0; c < 4; ++c) box[c] = static_cast<int>(r.bbox_xywh[c]);
      PoseResult p;
      p.obj_id = r.obj_id;
      p.score = r.score;
      p.cam_from_obj = poses_.at(key(r.obj_id, box));
      p.cam_from_obj.t_mm += offset_;
      out.push_back(p);
    }
    return out;
  }
  const std::vector<int>& obj_ids() const override { return obj_ids_; }
  std::string name() const override { return "oracle"; }

 private:
  static std::string key(int obj_id, const std::array<int, 4>& b) {
    std::ostringstream s;
    s << obj_id << ":" << b[0] << "," << b[1] << "," << b[2] << "," << b[3];
    return s.str();
  }
  Eigen::Vector3d offset_;
  std::map<std::string, Pose> poses_;
  std::set<int> ids_;
  std::vector<int> obj_ids_;
};

EvalOptions options_for(const fs::path& dataset) {
  EvalOptions o;
  o.split = dataset / "train_synt";
  o.progress = false;
  o.overlay_images = 2;
  return o;
}

const MetricsRow& row(const std::vector<MetricsRow>& rows, const std::string& name) {
  for (const auto& r : rows)
    if (r.name == name) return r;
  throw std::runtime_error("no row " + name);
}

TEST(Eval, GroundTruthPosesScorePerfectly) {
  const fs::path data = test::tiny_dataset();
  OracleEstimator oracle(data / "train_synt", Eigen::Vector3d::Zero());
  const EvalResult result = evaluate(oracle, options_for(data));
  ASSERT_GT(result.targets.size(), 3u);
  for (const TargetEval& t : result.targets) {
    EXPECT_TRUE(t.found);
    EXPECT_NEAR(t.add, 0, 1e-9);
    EXPECT_NEAR(t.mssd, 0, 1e-9);
    for (const double e : t.vsd) EXPECT_NEAR(e, 0, 1e-12);
  }
  const auto rows = summarise(result);
  const MetricsRow& all = row(rows, "all");
  EXPECT_EQ(all.targets, static_cast<int>(result.targets.size()));
  EXPECT_DOUBLE_EQ(all.add_002, 1.0);
  EXPECT_DOUBLE_EQ(all.deg2cm2, 1.0);
  EXPECT_DOUBLE_EQ(all.ar, 1.0);
  EXPECT_NEAR(all.auc_add_or_adds, 1.0, 1e-9);
}

TEST(Eval, ATranslationOffsetGivesThatAddAndItsRecalls) {
  const fs::path data = test::tiny_dataset();
  OracleEstimator oracle(data / "train_synt", Eigen::Vector3d(0, 0, 12));
  const EvalResult result = evaluate(oracle, options_for(data));
  for (const TargetEval& t : result.targets) {
    EXPECT_NEAR(t.add, 12, 1e-6);
    EXPECT_NEAR(t.te_mm, 12, 1e-9);
    EXPECT_NEAR(t.re_deg, 0, 1e-4);  // acos near 1: ~1e-6 deg of rounding
    EXPECT_LE(t.adds, 12 + 1e-6);
  }
  const auto rows = summarise(result);
  for (const auto& r : rows) {
    if (r.obj_id == 0) continue;
    const double d = result.objects.at(r.obj_id).diameter_mm;
    EXPECT_EQ(r.add_010, (result.objects.at(r.obj_id).symmetric || 12 < 0.1 * d) ? 1.0 : 0.0)
        << "obj " << r.obj_id;
    EXPECT_DOUBLE_EQ(r.deg2cm2, 1.0);  // 12 mm < 20 mm, 0 deg
  }
}

TEST(Eval, MissesWithOnlyAWrongTranslationAreTheTranslationsFault) {
  const fs::path data = test::tiny_dataset();
  OracleEstimator oracle(data / "train_synt", Eigen::Vector3d(0, 0, 500));  // far beyond 0.1 d
  const EvalResult result = evaluate(oracle, options_for(data));
  const auto rows = summarise(result);
  const MetricsRow& all = row(rows, "all");
  EXPECT_EQ(all.misses_010, all.targets);
  EXPECT_DOUBLE_EQ(all.miss_translation, 1.0);  // the true rotation does not save them
  EXPECT_DOUBLE_EQ(all.miss_rotation, 0.0);     // the true translation does
  EXPECT_DOUBLE_EQ(all.miss_both, 0.0);
  for (const TargetEval& t : result.targets) {
    EXPECT_NEAR(t.add_or_adds_true_t, 0, 1e-6);
    EXPECT_NEAR(t.add_or_adds_true_r, t.add_or_adds, 1e-6);
  }
  EXPECT_NE(misses_markdown(rows).find("| all | " + std::to_string(all.targets) +
                                       " | 0.0 | 100.0 | 0.0 |"),
            std::string::npos)
      << misses_markdown(rows);
}

TEST(Eval, MissingEstimatesCountAsFailures) {
  const fs::path data = test::tiny_dataset();
  const fs::path dir = test::fresh_dir();
  OracleEstimator oracle(data / "train_synt", Eigen::Vector3d::Zero());
  // Detections: the ground-truth box of only the first target of each image, plus a duplicate
  // with a lower score (top-1 keeps one).
  EvalOptions o = options_for(data);
  const EvalResult full = evaluate(oracle, o);
  nlohmann::json detections = nlohmann::json::array();
  std::set<std::pair<int, int>> seen;
  int expected_found = 0;
  for (const TargetEval& t : full.targets) {
    if (!seen.insert({t.scene_id, t.im_id}).second) continue;
    const SceneGtInfo info =
        read_scene_gt_info(data / "train_synt" / zero_padded6(t.scene_id) / "scene_gt_info.json");
    const auto& b = info.at(t.im_id)[t.gt_index].bbox_visib;
    for (const double score : {0.9, 0.4})
      detections.push_back({{"scene_id", t.scene_id},
                            {"image_id", t.im_id},
                            {"category_id", t.obj_id},
                            {"bbox", {b[0], b[1], b[2], b[3]}},
                            {"score", score},
                            {"time", 0.1}});
    ++expected_found;
  }
  std::ofstream(dir / "detections.json") << detections.dump();
  o.detections = dir / "detections.json";
  const EvalResult result = evaluate(oracle, o);
  ASSERT_EQ(result.targets.size(), full.targets.size());
  int found = 0;
  for (const TargetEval& t : result.targets) {
    found += t.found ? 1 : 0;
    if (!t.found) {
      EXPECT_TRUE(std::isinf(t.add_or_adds));
    }
  }
  EXPECT_EQ(found, expected_found);
  const std::vector<MetricsRow> rows = summarise(result);  // row() refers into it
  const MetricsRow& all = row(rows, "all");
  EXPECT_NEAR(all.add_010, static_cast<double>(expected_found) / result.targets.size(), 1e-12);
  EXPECT_EQ(all.estimated, expected_found);
}

TEST(Eval, ReportFilesAndTheBopResultsRoundTrip) {
  const fs::path data = test::tiny_dataset();
  const fs::path dir = test::fresh_dir();
  BaselineEstimator baseline({(data / "train_synt").string()}, {});
  const EvalResult result = evaluate(baseline, options_for(data));
  write_eval_report(dir, result);
  for (const char* file : {"metrics.md", "metrics.json", "targets.csv", "add_curve.png",
                           "adds_auc_curve.png", "overlays.jpg", "index.md"})
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  // METHOD_DATASET-SPLIT.csv as bop_toolkit names results ('_' and '-' dropped inside parts).
  fs::path csv;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".csv" &&
        entry.path().filename().string().rfind("baseline_", 0) == 0)
      csv = entry.path();
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv.filename().string().substr(csv.filename().string().size() - 15), "-train-synt.csv");
  const auto estimates = report::read_bop_results(csv);
  EXPECT_EQ(estimates.size(), result.estimates.size());
  // The baseline's translation lies on the ray through the box centre.
  for (size_t i = 0; i < result.targets.size(); ++i) {
    const TargetEval& t = result.targets[i];
    ASSERT_TRUE(t.found);
    EXPECT_GT(t.est.t_mm.z(), 0);
  }
  std::ifstream md(dir / "metrics.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("| all |"), std::string::npos);
}

TEST(Baseline, MeanRotationOfIdenticalRotationsIsThatRotation) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_LT((project_to_rotation(5 * r) - r).norm(), 1e-12);
  EXPECT_NEAR(project_to_rotation(-r).determinant(), 1.0, 1e-12);
  cv::Mat depth(10, 10, CV_32F, cv::Scalar(0));
  depth(cv::Rect(2, 2, 3, 3)) = 500;
  depth.at<float>(2, 2) = 900;
  EXPECT_DOUBLE_EQ(median_depth_in_box(depth, {0, 0, 9, 9}), 500);
  EXPECT_DOUBLE_EQ(median_depth_in_box(depth, {6, 6, 3, 3}), 0);
}

// ---- the command line, with a tiny trained checkpoint ----

int run(const std::string& command, std::string* output = nullptr) {
  const std::string log =
      (fs::temp_directory_path() / ("rdpn-eval-test-" + std::to_string(::getpid()) + ".log"))
          .string();
  const int status = std::system((command + " > " + log + " 2>&1").c_str());
  if (output) {
    std::ifstream in(log);
    *output = std::string((std::istreambuf_iterator<char>(in)), {});
  }
  return WEXITSTATUS(status);
}

fs::path tiny_checkpoint(const fs::path& dir) {
  TrainConfig c = test::tiny_config(dir / "run");
  c.run.steps = 2;
  FitOptions o;
  o.progress = false;
  return fit(c, o).checkpoint;
}

// Rotation and translation errors (degrees, mm) of the estimates of every instance of `dataset`
// through NetworkEstimator with `options` (the pose head by default): the whole path from the
// network's output (crop, 6D rotation, allocentric -> egocentric, SITE, or the depth fit) to R
// and t. The rotation error is the smallest over the object's symmetries.
struct PoseErrors {
  std::vector<double> re_deg, te_mm;
};
PoseErrors pose_errors(const NetworkEstimatorOptions& options, const Dataset& dataset) {
  NetworkEstimator estimator(options);
  PoseErrors errors;
  for (size_t i = 0; i < dataset.size(); ++i) {
    const InstanceRef& ref = dataset.instance(i);
    const Frame frame = dataset.load_frame(ref);
    const RgbdImage image{frame.bgr, frame.depth_mm, frame.k};
    const Pose est = estimator
                         .estimate(image, {{ref.obj_id,
                                            {ref.bbox_visib[0], ref.bbox_visib[1],
                                             ref.bbox_visib[2], ref.bbox_visib[3]},
                                            1}})[0]
                         .cam_from_obj;
    const Pose& gt = frame.gt[ref.gt_index].cam_from_obj;
    double re = 180;
    for (const Pose& s : metrics::symmetry_transforms(dataset.db().at(ref.obj_id).info))
      re = std::min(re, metrics::rotation_error_deg(est.R, gt.R * s.R));
    errors.re_deg.push_back(re);
    errors.te_mm.push_back((est.t_mm - gt.t_mm).norm());
  }
  return errors;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// A network overfitted on four instances, evaluated on them: its translations must be far better
// than the untrained network's (the test-time crops are the training crops: no jitter, no
// augmentation), which checks the whole decode path (crop, SITE, allocentric -> egocentric).
TEST(NetworkEstimator, OverfittedNetworkRecoversItsTrainingPoses) {
  const fs::path dir = test::fresh_dir();
  TrainConfig c = test::tiny_config(dir / "run");
  c.run.steps = 150;
  c.optim.lr = 0.004;
  c.run.checkpoint_every = 1000;
  FitOptions o;
  o.progress = false;
  Dataset dataset(c.data, c.object_table_options());
  TrainConfig untrained = c;
  untrained.run.steps = 1;
  untrained.optim.lr = 1e-12;  // one step that changes nothing measurable
  untrained.run.out = (dir / "untrained").string();
  const fs::path trained_file = fit(c, o).checkpoint, untrained_file = fit(untrained, o).checkpoint;
  const auto median_te = [&](const fs::path& checkpoint, PoseSource source = PoseSource::kHead) {
    NetworkEstimatorOptions options;
    options.checkpoint = checkpoint;
    options.threads = 1;
    options.dense_fit.source = source;
    options.dense_fit.icp = source == PoseSource::kFit;
    // 150 steps teach the tiny network where the object is, not yet a confident mask (its
    // maximum is 0.1-0.3 on these crops): a low threshold gives the fit its pixels.
    options.dense_fit.mask_threshold = 0.05;
    return median(pose_errors(options, dataset).te_mm);
  };
  const double trained = median_te(trained_file), before = median_te(untrained_file);
  const double fitted = median_te(trained_file, PoseSource::kFit);
  std::printf(
      "median translation error: untrained %.1f mm, overfitted %.1f mm, its fit + ICP %.1f mm\n",
      before, trained, fitted);
  EXPECT_LT(trained, 0.3 * before);
  // The 3D-3D fit of its coordinates to the (clean) depth, refined by ICP, does better still
  // (measured median 16.9 -> 11.1 mm; one of the four fits, of an object close to two others
  // with the low mask threshold, lands 271 mm off, which is why this is a median): the fit path
  // decodes the same maps and uses the depth.
  EXPECT_LT(fitted, trained);
}

// A small network overfits 8 fixed crops (no jitter, no augmentation): through its pose head
// alone, decoded by NetworkEstimator, it gives back their rotations and translations. A
// transposed rotation or a wrong allocentric conversion anywhere on the path fails this.
TEST(NetworkEstimator, OverfittedHeadGivesRotationBelow5DegreesAndTranslationBelow5mm) {
  const fs::path dir = test::fresh_dir();
  TrainConfig c = test::tiny_config(dir / "run");
  c.data.max_instances = 8;
  c.run.batch_size = 8;
  c.run.steps = 400;  // measured: medians 0.6 deg, 0.8 mm (250 steps: 2.1 deg, 0.7 mm)
  c.optim.lr = 0.004;
  c.run.checkpoint_every = 100000;
  c.run.log_every = 50;
  // The cosine decay over the second half: with the rate flat to the end (tiny_config's), the
  // same 400 steps leave the translations at a median 16 mm.
  c.schedule.anneal_point = 0.5;
  FitOptions o;
  o.progress = false;
  Dataset dataset(c.data, c.object_table_options());
  ASSERT_EQ(dataset.size(), 8u);
  NetworkEstimatorOptions options;
  options.checkpoint = fit(c, o).checkpoint;
  options.threads = 1;
  const PoseErrors errors = pose_errors(options, dataset);
  for (size_t i = 0; i < errors.re_deg.size(); ++i)
    std::printf("crop %zu: rotation error %.2f deg, translation error %.2f mm\n", i,
                errors.re_deg[i], errors.te_mm[i]);
  EXPECT_LT(median(errors.re_deg), 5.0);
  EXPECT_LT(median(errors.te_mm), 5.0);
}

TEST(Cli, EvalAndInferWithATinyCheckpoint) {
  const fs::path data = test::tiny_dataset();
  const fs::path dir = test::fresh_dir();
  const fs::path checkpoint = tiny_checkpoint(dir);
  const std::string train = RDPN_TRAIN_BINARY;
  std::string output;
  ASSERT_EQ(
      run(train + " eval --checkpoint " + checkpoint.string() + " --dataset " + data.string() +
              " --split train_synt --out " + (dir / "eval").string() + " --threads 1 --quiet",
          &output),
      0)
      << output;
  EXPECT_NE(output.find("| all |"), std::string::npos) << output;
  EXPECT_TRUE(fs::exists(dir / "eval" / "index.md"));
  // The pose from the depth fit, and a bad --pose named in its error.
  const std::string eval_fit = train + " eval --checkpoint " + checkpoint.string() + " --dataset " +
                               data.string() +
                               " --split train_synt --threads 1 --quiet --max-images 2";
  ASSERT_EQ(run(eval_fit + " --out " + (dir / "eval_fit").string() + " --pose fit --icp", &output),
            0)
      << output;
  EXPECT_NE(output.find("| all |"), std::string::npos) << output;
  EXPECT_NE(run(eval_fit + " --out " + (dir / "eval_bad").string() + " --pose pnp", &output), 0);
  EXPECT_NE(output.find("--pose"), std::string::npos) << output;
  EXPECT_NE(output.find("pnp"), std::string::npos) << output;
  // --metrics-models replaces the models of the metrics only: the network still loads its own,
  // and an empty folder there is an error that names it.
  fs::create_directories(dir / "no_models");
  EXPECT_NE(run(train + " eval --checkpoint " + checkpoint.string() + " --dataset " +
                    data.string() + " --split train_synt --out " + (dir / "eval2").string() +
                    " --metrics-models " + (dir / "no_models").string() + " --threads 1 --quiet",
                &output),
            0);
  EXPECT_NE(output.find("no_models"), std::string::npos) << output;

  // infer on image 0 of the split with its ground-truth boxes.
  const fs::path scene = data / "train_synt" / "000000";
  const SceneGt gt = read_scene_gt(scene / "scene_gt.json");
  const int im_id = gt.begin()->first;
  const SceneGtInfo info = read_scene_gt_info(scene / "scene_gt_info.json");
  const std::vector<int> trained_ids = read_checkpoint_info(checkpoint).obj_ids;
  nlohmann::json boxes = nlohmann::json::array();
  for (size_t g = 0; g < gt.at(im_id).size(); ++g) {
    const auto& b = info.at(im_id)[g].bbox_visib;
    const int obj_id = gt.at(im_id)[g].obj_id;
    if (b[2] > 0 && std::count(trained_ids.begin(), trained_ids.end(), obj_id) > 0)
      boxes.push_back({{"obj_id", gt.at(im_id)[g].obj_id}, {"bbox", {b[0], b[1], b[2], b[3]}}});
  }
  std::ofstream(dir / "boxes.json") << boxes.dump();
  const std::string im = zero_padded6(im_id);
  const std::string base = train + " infer --checkpoint " + checkpoint.string() + " --rgb " +
                           (scene / "rgb" / (im + ".png")).string() + " --depth " +
                           (scene / "depth" / (im + ".png")).string() + " --threads 1";
  const std::string camera = " --camera " + (data / "camera.json").string();
  ASSERT_EQ(run(base + camera + " --boxes " + (dir / "boxes.json").string() + " --out " +
                    (dir / "infer").string(),
                &output),
            0)
      << output;
  std::ifstream poses_in(dir / "infer" / "poses.json");
  const nlohmann::json poses = nlohmann::json::parse(poses_in);
  ASSERT_EQ(poses.size(), boxes.size());
  EXPECT_EQ(poses[0]["R"].size(), 9u);
  EXPECT_TRUE(fs::exists(dir / "infer" / "overlay.png"));

  // Clear errors: unknown object, a box outside the image, depth in the wrong unit, image size.
  nlohmann::json bad = boxes;
  bad[0]["obj_id"] = 999;
  std::ofstream(dir / "unknown.json") << bad.dump();
  EXPECT_NE(run(base + camera + " --boxes " + (dir / "unknown.json").string(), &output), 0);
  EXPECT_NE(output.find("999"), std::string::npos) << output;
  for (const nlohmann::json& id : {nlohmann::json(4.7), nlohmann::json(1e20)}) {
    bad = boxes;
    bad[0]["obj_id"] = id;  // not an id, and no silent conversion to one
    std::ofstream(dir / "not_an_id.json") << bad.dump();
    EXPECT_EQ(run(base + camera + " --boxes " + (dir / "not_an_id.json").string(), &output), 2);
    EXPECT_NE(output.find("obj_id: expected an object id"), std::string::npos) << output;
  }
  // Counts and fractions out of their range are refused by the flags themselves.
  for (const char* flag : {" --threads 0", " --batch 0", " --visib-min 2"}) {
    EXPECT_EQ(
        run(train + " eval --checkpoint " + checkpoint.string() + " --dataset " + data.string() +
                " --split train_synt --out " + (dir / "eval_bad").string() + " --quiet" + flag,
            &output),
        2)
        << flag;
    EXPECT_EQ(output.find("internal error"), std::string::npos) << output;
  }
  bad = boxes;
  bad[0]["bbox"] = {5000, 10, 20, 20};
  std::ofstream(dir / "outside.json") << bad.dump();
  EXPECT_NE(run(base + camera + " --boxes " + (dir / "outside.json").string(), &output), 0);
  EXPECT_NE(output.find("bbox"), std::string::npos) << output;
  EXPECT_NE(
      run(base + camera + " --boxes " + (dir / "boxes.json").string() + " --depth-scale 0.0001",
          &output),
      0);
  EXPECT_NE(output.find("depth_scale"), std::string::npos) << output;
  nlohmann::json cam;
  {
    std::ifstream in(data / "camera.json");
    cam = nlohmann::json::parse(in);
  }
  cam["width"] = cam["width"].get<int>() / 2;
  std::ofstream(dir / "small_camera.json") << cam.dump();
  EXPECT_NE(run(base + " --camera " + (dir / "small_camera.json").string() + " --boxes " +
                    (dir / "boxes.json").string(),
                &output),
            0);
  EXPECT_NE(output.find("size"), std::string::npos) << output;
}

}  // namespace
}  // namespace rdpn::train
