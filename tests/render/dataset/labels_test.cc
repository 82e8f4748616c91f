// rdpn-render labels (render/dataset/dataset_labels.h): label files of existing BOP splits.
#include <gtest/gtest.h>
#include <unistd.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "render/dataset/dataset_labels.h"
#include "render/io/bop_io.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/models/object_db.h"
#include "render/raycast/gt_info.h"
#include "render/raycast/label_renderer.h"
#include "render/util/error.h"
#include "render/util/json_io.h"
#include "tests/render/error_of.h"
#include "tests/render/labels_equal.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"
#include "tests/render/test_process.h"
#include "tests/render/test_scenes.h"
#include "tests/render/test_shell.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << bytes;
}

/// write_image into a folder that may not exist yet.
void write_new_image(const fs::path& file, const cv::Mat& image) {
  fs::create_directories(file.parent_path());
  write_image(file, image);
}

using test::read_tree;

using Outcome = test::ShellOutcome;

Outcome run_cli(const std::string& arguments) {
  return test::run_shell(test::render_binary().string() + " " + arguments);
}

using test::error_of;

using test::labels_equal;

using test::instance_at;

// --- a split written by `rdpn-render scenes` -----------------------------------------------

class LabelsScenes : public ::testing::Test {
 protected:
  /// Models and a split rendered by `rdpn-render scenes`, made once for the suite.
  static void SetUpTestSuite() {
    suite_dir_ = new fs::path(fs::temp_directory_path() /
                              ("rdpn-test-" + std::to_string(::getpid()) + "-LabelsScenes"));
    fs::remove_all(*suite_dir_);
    ObjectDb db;
    db.add(test::make_model(1, test::make_box(70, 50, 30), 16));
    db.add(test::make_model(2, test::make_uv_sphere(35, 48, 24), 16));
    db.add(test::make_model(3, test::make_box(110, 30, 30), 16));
    db.save(*suite_dir_ / "models");
    const Outcome scenes = run_cli("scenes --models " + (*suite_dir_ / "models").string() +
                                   " --out " + (*suite_dir_ / "reference").string() +
                                   " --scenes 2 --views 3 --objects 3 --seed 11");
    if (scenes.exit_code != 0) suite_error_ = new std::string(scenes.output);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*suite_dir_);
    delete suite_dir_;
    delete suite_error_;
    suite_dir_ = nullptr;
    suite_error_ = nullptr;
  }
  void SetUp() override {
    ASSERT_EQ(suite_error_, nullptr) << *suite_error_;
    dir_ = test::fresh_temp_dir();
    fs::copy(*suite_dir_, dir_, fs::copy_options::recursive);
    fs::copy(dir_ / "reference", dir_ / "data", fs::copy_options::recursive);
    split_ = dir_ / "data" / "train_synt";
    for (int scene : {0, 1}) strip(scene);
  }
  /// Removes what `labels` writes from a scene of data/.
  void strip(int scene) {
    const fs::path dir = split_ / zero_padded6(scene);
    for (const char* sub : {"labels", "mask", "mask_visib"}) fs::remove_all(dir / sub);
    fs::remove(dir / "scene_gt_info.json");
  }
  std::string labels_command(const std::string& extra = "") const {
    return "labels --dataset " + (dir_ / "data").string() + " --split train_synt --models " +
           (dir_ / "models").string() + extra;
  }
  LabelsDatasetOptions options() const {
    LabelsDatasetOptions options;
    options.dataset_dir = dir_ / "data";
    options.split = "train_synt";
    options.models_dir = dir_ / "models";
    return options;
  }
  fs::path dir_, split_;
  static fs::path* suite_dir_;
  static std::string* suite_error_;
};

fs::path* LabelsScenes::suite_dir_ = nullptr;
std::string* LabelsScenes::suite_error_ = nullptr;

TEST_F(LabelsScenes, ReproducesTheScenesFilesByteForByte) {
  const Outcome outcome = run_cli(labels_command());
  ASSERT_EQ(outcome.exit_code, 0) << outcome.output;
  EXPECT_NE(outcome.output.find("6 images written"), std::string::npos) << outcome.output;
  const auto reference = read_tree(dir_ / "reference"), produced = read_tree(dir_ / "data");
  ASSERT_GT(reference.size(), 40u);
  EXPECT_EQ(reference.size(), produced.size());
  for (const auto& [path, bytes] : reference) {
    ASSERT_TRUE(produced.count(path)) << path;
    EXPECT_TRUE(produced.at(path) == bytes) << path << " differs";
  }
  for (const auto& [path, bytes] : produced) EXPECT_TRUE(reference.count(path)) << path;
}

TEST_F(LabelsScenes, SameFilesWithOneOrTwoThreads) {
  ASSERT_EQ(run_cli(labels_command(" --threads 1")).exit_code, 0);
  const auto one = read_tree(dir_ / "data");
  for (int scene : {0, 1}) strip(scene);
  ASSERT_EQ(run_cli(labels_command(" --threads 2")).exit_code, 0);
  EXPECT_TRUE(one == read_tree(dir_ / "data"));
}

TEST_F(LabelsScenes, ResumesAnInterruptedRun) {
  ASSERT_EQ(run_cli(labels_command()).exit_code, 0);
  const auto complete = read_tree(dir_ / "data");
  // An interrupted run: scene 0 had written image 0 and the masks of image 1 (one of them
  // half-written), scene 1 nothing but its marker; a temporary file is left behind.
  const fs::path scene0 = split_ / "000000";
  const fs::file_time_type image0_time = fs::last_write_time(scene0 / "labels" / "000000.exr");
  fs::remove(scene0 / "labels" / "000001.exr");
  fs::remove(scene0 / "labels" / "000002.exr");
  fs::remove(scene0 / "mask" / "000002_000000.png");
  write_bytes(scene0 / "mask_visib" / "000001_000000.png", "\x89PNG half");
  write_bytes(scene0 / "labels" / ".tmp-99999-000001.exr", "partial");
  fs::remove(scene0 / "scene_gt_info.json");
  write_bytes(scene0 / ".rdpn-labels-partial", "");
  strip(1);
  write_bytes(split_ / "000001" / ".rdpn-labels-partial", "");

  const LabelsRunSummary summary = label_dataset(options());
  EXPECT_EQ(summary.scenes_resumed, 2);
  EXPECT_EQ(summary.images_resumed, 1);
  EXPECT_EQ(summary.images_written, 5);
  EXPECT_TRUE(complete == read_tree(dir_ / "data"));
  EXPECT_EQ(fs::last_write_time(scene0 / "labels" / "000000.exr"), image0_time)
      << "a complete image was written again";
}

TEST_F(LabelsScenes, KilledAtRandomPointsAndResumedGivesTheSameBytes) {
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(run_cli(labels_command()).exit_code, 0);
  const auto straight = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - start);
  const auto complete = read_tree(dir_ / "data");
  for (int scene : {0, 1}) strip(scene);
  // Six runs, each killed at a random point of the first third of an uninterrupted run's time
  // (fixed seed), each resuming what the one before left; then one to the end.
  const std::vector<std::string> arguments = {
      "labels",     "--dataset", (dir_ / "data").string(),   "--split",
      "train_synt", "--models",  (dir_ / "models").string(), "--threads",
      "2"};
  std::mt19937 random(3);
  // Points within the first third: the first two runs are killed whatever the machine's load.
  std::uniform_int_distribution<int64_t> point(0, straight.count() / 3);
  int killed = 0;
  for (int attempt = 0; attempt < 6; ++attempt) {
    killed += test::run_render_killed_after(arguments, std::chrono::milliseconds(point(random)));
  }
  EXPECT_GE(killed, 2) << "too few runs were killed before they finished";
  ASSERT_EQ(run_cli(labels_command()).exit_code, 0);
  EXPECT_TRUE(complete == read_tree(dir_ / "data"));
  EXPECT_FALSE(fs::exists(labels_lock_file(split_)));
}

TEST_F(LabelsScenes, OneRunPerSplitAtATime) {
  const fs::path lock = labels_lock_file(split_);
  {
    const DatasetLabeler first(options());
    EXPECT_TRUE(fs::exists(lock));
    // A second labeler of the split, in this process or another, is refused before it looks at
    // (or writes) anything, with the split and the holder named.
    const std::string message = error_of([&] { DatasetLabeler second(options()); });
    for (const std::string& part : {split_.string(), "process " + std::to_string(::getpid())}) {
      EXPECT_NE(message.find(part), std::string::npos) << part << ": " << message;
    }
    const Outcome cli = run_cli(labels_command());
    EXPECT_EQ(cli.exit_code, 2) << cli.output;
    EXPECT_NE(cli.output.find(".lock-labels"), std::string::npos) << cli.output;
    EXPECT_FALSE(fs::exists(split_ / "000000" / "labels")) << "the refused run wrote nothing";
  }
  // The lock goes with its holder.
  EXPECT_FALSE(fs::exists(lock));
  EXPECT_EQ(run_cli(labels_command()).exit_code, 0);
  EXPECT_FALSE(fs::exists(lock));
}

TEST_F(LabelsScenes, CompleteScenesAreSkipped) {
  ASSERT_EQ(run_cli(labels_command()).exit_code, 0);
  const fs::path exr = split_ / "000001" / "labels" / "000000.exr";
  const fs::file_time_type before = fs::last_write_time(exr);
  const Outcome again = run_cli(labels_command());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("scene 000001: complete"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("0 images written"), std::string::npos) << again.output;
  EXPECT_EQ(fs::last_write_time(exr), before);
}

TEST_F(LabelsScenes, RefusesToOverwriteOtherFiles) {
  // Scene 0 has mask files that no labels run made (no marker), e.g. a dataset's own masks.
  ASSERT_EQ(run_cli(labels_command()).exit_code, 0);
  fs::remove_all(split_ / "000000" / "labels");
  fs::remove(split_ / "000000" / "scene_gt_info.json");
  strip(1);
  const std::string mask = read_bytes(split_ / "000000" / "mask" / "000000_000000.png");
  write_bytes(split_ / "000000" / "mask_visib" / "000000_000000.png", "not ours");

  const Outcome refused = run_cli(labels_command());
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  for (const char* expected : {"000000/", "mask/ (9 files)", "mask_visib/ (9 files)", "--overwrite",
                               "nothing was written"}) {
    EXPECT_NE(refused.output.find(expected), std::string::npos) << expected << "\n"
                                                                << refused.output;
  }
  EXPECT_EQ(read_bytes(split_ / "000000" / "mask_visib" / "000000_000000.png"), "not ours");
  EXPECT_FALSE(fs::exists(split_ / "000000" / "labels"));
  EXPECT_FALSE(fs::exists(split_ / "000001" / "labels"));
  EXPECT_FALSE(fs::exists(split_ / "000001" / ".rdpn-labels-partial"));

  const Outcome replaced = run_cli(labels_command(" --overwrite"));
  ASSERT_EQ(replaced.exit_code, 0) << replaced.output;
  EXPECT_EQ(read_bytes(split_ / "000000" / "mask" / "000000_000000.png"), mask);
  EXPECT_TRUE(read_tree(dir_ / "reference") == read_tree(dir_ / "data"));
}

TEST_F(LabelsScenes, OverwriteReplacesCompleteScenes) {
  ASSERT_EQ(run_cli(labels_command()).exit_code, 0);
  const fs::path exr = split_ / "000000" / "labels" / "000001.exr";
  write_bytes(exr, "stale");
  // A complete scene (scene_gt_info.json and every label file exist) is skipped ...
  EXPECT_EQ(label_dataset(options()).images_written, 0);
  EXPECT_EQ(read_bytes(exr), "stale");
  // ... unless asked.
  LabelsDatasetOptions overwrite = options();
  overwrite.overwrite = true;
  EXPECT_EQ(label_dataset(overwrite).images_written, 6);
  EXPECT_TRUE(read_tree(dir_ / "reference") == read_tree(dir_ / "data"));
}

// --- hand-made splits ----------------------------------------------------------------------

/// A split of one scene written field by field: models 1 (front quad) and 2 (back quad), a small
/// camera, optional depth PNGs and rgb images.
class LabelsHandMade : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_temp_dir();
    ObjectDb db;
    // Front quad x in [-150, 0], y in [-150, 150] at z = 500; back quad +-240 at z = 520.
    db.add(test::make_model(1, test::make_quad(-150, -150, 0, 150), 4));
    db.add(test::make_model(2, test::make_quad(-240, -240, 240, 240), 4));
    db.add(test::make_model(3, test::make_box(40, 40, 40), 4));
    db.save(dir_ / "data" / "models");
    camera_.fx = camera_.fy = 50;
    camera_.cx = 31.5;
    camera_.cy = 23.5;
    camera_.width = 64;
    camera_.height = 48;
    scene_.dir = dir_ / "data" / "test" / "000003";
    fs::create_directories(scene_.dir);
  }
  void write_split(const SceneGt& gt, const std::vector<Intrinsics>& cameras) {
    write_scene_gt(scene_.scene_gt(), gt);
    SceneCamera scene_camera;
    size_t i = 0;
    for (const auto& item : gt) {
      ImageCamera camera;
      camera.intrinsics = cameras[std::min(i++, cameras.size() - 1)];
      camera.depth_scale = 0.1;
      scene_camera[item.first] = camera;
    }
    write_scene_camera(scene_.scene_camera(), scene_camera);
  }
  void write_dataset_camera() {
    ImageCamera camera;
    camera.intrinsics = camera_;
    write_camera_json(dir_ / "data" / "camera.json", camera);
  }
  LabelsDatasetOptions options() const {
    LabelsDatasetOptions options;
    options.dataset_dir = dir_ / "data";
    options.split = "test";
    return options;
  }
  fs::path dir_;
  Intrinsics camera_;
  ScenePaths scene_;
};

// Measured depth by rows: 0 (none), 500 (the front quad), 510, 480 (in front of both), 505.3.
float measured_at(int v) {
  if (v < 10) return 0.0f;
  if (v < 18) return 500.0f;
  if (v < 26) return 510.0f;
  if (v < 34) return 480.0f;
  return 505.3f;
}

TEST_F(LabelsHandMade, Bop19VisibilityWithMeasuredDepth) {
  write_dataset_camera();
  write_split({{0, {instance_at(1, 0, 0, 500), instance_at(2, 0, 0, 520)}}}, {camera_});
  std::vector<float> measured(64 * 48);
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) measured[v * 64 + u] = measured_at(v);
  }
  write_new_image(scene_.depth(0), depth_to_png16(measured, 64, 48, 0.1, "test"));

  const LabelsRunSummary summary = label_dataset(options());
  EXPECT_EQ(summary.images_bop19, 1);
  const cv::Mat front = read_image(scene_.mask_visib(0, 0));
  const cv::Mat back = read_image(scene_.mask_visib(0, 1));
  const LabelImage labels = read_label_exr(scene_.labels(0), 64, 48);

  // Silhouettes: pixel centres u = 31.5 + x / 10 (front), 31.5 + x * 50 / 520 (back).
  auto in_front = [](int u, int v) { return u >= 17 && u <= 31 && v >= 9 && v <= 38; };
  auto in_back = [](int u, int v) { return u >= 9 && u <= 54 && v >= 1 && v <= 46; };
  // bop_toolkit's rule on distances: visible when d_model - d_measured <= 15 or no measurement.
  auto visible = [&](int u, int v, double z_model) {
    const double z = measured_at(v);
    if (z == 0) return true;
    const double f = std::sqrt(1 + std::pow((u - 31.5) / 50, 2) + std::pow((v - 23.5) / 50, 2));
    return (z_model - z) * f <= 15;
  };
  int front_count = 0, back_count = 0, valid_back = 0, overlap_both = 0;
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      const bool f = in_front(u, v) && visible(u, v, 500);
      const bool b = in_back(u, v) && visible(u, v, 520);
      ASSERT_EQ(front.at<uint8_t>(v, u) == 255, f) << "front (" << u << ", " << v << ")";
      ASSERT_EQ(back.at<uint8_t>(v, u) == 255, b) << "back (" << u << ", " << v << ")";
      front_count += f;
      back_count += b;
      valid_back += in_back(u, v) && measured_at(v) > 0;
      overlap_both += f && b;
      // The label file keeps the rendered instance-id partition.
      const uint32_t expected_id = in_front(u, v) ? 1 : in_back(u, v) ? 2 : 0;
      ASSERT_EQ(labels.instance[v * 64 + u], expected_id) << u << ", " << v;
    }
  }
  EXPECT_GT(overlap_both, 0) << "rows 18..25: both visible where the front quad hides the back";
  // Rows 34..: the back quad is 14.7 mm behind the measured depth but > 15 mm in distance.
  for (int v = 34; v <= 46; ++v) {
    for (int u = 9; u <= 54; ++u) EXPECT_EQ(back.at<uint8_t>(v, u), 0) << u << ", " << v;
  }
  // Rows 10..17: the front quad is measured, the back is 20 mm behind it.
  EXPECT_EQ(front.at<uint8_t>(12, 20), 255);
  EXPECT_EQ(back.at<uint8_t>(12, 40), 0);
  // Rows < 10: no measurement, visible.
  EXPECT_EQ(back.at<uint8_t>(5, 40), 255);

  const SceneGtInfo info = read_scene_gt_info(scene_.scene_gt_info());
  const GtInfo& back_info = info.at(0).at(1);
  EXPECT_EQ(info.at(0).at(0).px_count_visib, front_count);
  EXPECT_EQ(back_info.px_count_visib, back_count);
  EXPECT_EQ(back_info.px_count_all, 46 * 46);
  EXPECT_EQ(back_info.px_count_valid, valid_back);
  EXPECT_DOUBLE_EQ(back_info.visib_fract, static_cast<double>(back_count) / (46 * 46));
  EXPECT_EQ(back_info.bbox_visib, (std::array<int, 4>{9, 1, 45, 24}));

  // The partition rule on the same split: disjoint masks, the instance-id pass.
  LabelsDatasetOptions partition = options();
  partition.visibility = VisibilityMode::kPartition;
  partition.overwrite = true;
  EXPECT_EQ(label_dataset(partition).images_partition, 1);
  const cv::Mat front_p = read_image(scene_.mask_visib(0, 0));
  const cv::Mat back_p = read_image(scene_.mask_visib(0, 1));
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      ASSERT_EQ(front_p.at<uint8_t>(v, u) == 255, in_front(u, v));
      ASSERT_EQ(back_p.at<uint8_t>(v, u) == 255, in_back(u, v) && !in_front(u, v));
    }
  }
  // A larger delta makes the back quad visible in rows 34.. (15.5 mm in distance at (30, 40)).
  LabelsDatasetOptions wide = options();
  wide.visib_delta_mm = 16;
  wide.overwrite = true;
  label_dataset(wide);
  EXPECT_EQ(read_image(scene_.mask_visib(0, 1)).at<uint8_t>(40, 30), 255);
}

TEST_F(LabelsHandMade, JpgRgbNoDepthAndPerImageCameras) {
  // No depth/, no camera.json: the size comes from rgb/*.jpg; each image has its own K.
  Intrinsics wide = camera_, shifted = camera_;
  wide.fx = wide.fy = 40;
  shifted.cx = 28.5;
  const SceneGt gt = {{0, {instance_at(3, 0, 0, 400), instance_at(1, 40, 0, 600)}},
                      {4, {instance_at(3, 30, 10, 450)}},
                      {7, {}}};
  write_split(gt, {camera_, wide, shifted});
  const cv::Mat rgb(48, 64, CV_8UC3, cv::Scalar(30, 90, 150));
  for (int im_id : {0, 4, 7}) write_new_image(scene_.rgb(im_id, ".jpg"), rgb);

  const LabelsRunSummary summary = label_dataset(options());
  EXPECT_EQ(summary.images_written, 3);
  EXPECT_EQ(summary.images_bop19, 3);  // against the rendered depth: there is no depth PNG
  const ObjectDb db = ObjectDb::load(dir_ / "data" / "models");
  const LabelRenderer renderer(db);
  const SceneCamera cameras = read_scene_camera(scene_.scene_camera(), 64, 48);
  const SceneGtInfo info = read_scene_gt_info(scene_.scene_gt_info());
  ASSERT_EQ(info.size(), 3u);
  for (const auto& [im_id, instances] : gt) {
    const RenderedFrame expected = renderer.render(cameras.at(im_id).intrinsics, instances);
    EXPECT_TRUE(labels_equal(read_label_exr(scene_.labels(im_id), instance_anchors(db, instances)),
                             expected.labels))
        << im_id;
    std::vector<float> read_back;
    depth_as_read_back(expected.labels.depth_mm, cameras.at(im_id).depth_scale, read_back);
    const std::vector<cv::Mat> visible = bop19_visible_masks(
        renderer, cameras.at(im_id).intrinsics, instances, expected, read_back, kBop19DeltaMm);
    const std::vector<GtInfo> gt_info =
        compute_gt_info(expected.amodal, visible, expected.labels.depth_mm, 64, 48);
    ASSERT_EQ(info.at(im_id).size(), instances.size());
    for (size_t i = 0; i < instances.size(); ++i) {
      EXPECT_EQ(cv::countNonZero(read_image(scene_.mask(im_id, i)) != expected.amodal[i].mask), 0);
      EXPECT_EQ(cv::countNonZero(read_image(scene_.mask_visib(im_id, i)) != visible[i]), 0);
      EXPECT_EQ(info.at(im_id)[i].px_count_visib, gt_info[i].px_count_visib);
      EXPECT_EQ(info.at(im_id)[i].px_count_valid, gt_info[i].px_count_valid);
      EXPECT_EQ(info.at(im_id)[i].bbox_obj, gt_info[i].bbox_obj);
    }
  }
  EXPECT_FALSE(fs::exists(scene_.dir / ".rdpn-labels-partial"));
  EXPECT_FALSE(fs::exists(scene_.dir / "depth"));
}

TEST_F(LabelsHandMade, Bop19ByDefaultAndThePartitionOnRequest) {
  write_dataset_camera();
  const SceneGt gt = {{0, {instance_at(1, 0, 0, 500), instance_at(2, 0, 0, 510)}}};
  write_split(gt, {camera_});
  const ObjectDb db = ObjectDb::load(dir_ / "data" / "models");
  const LabelRenderer renderer(db);
  const RenderedFrame frame = renderer.render(camera_, gt.at(0));
  write_new_image(scene_.depth(0), depth_to_png16(frame.labels.depth_mm, 64, 48, 0.1, "test"));
  // The back quad is 10 mm behind the front one: by BOP's rule (within 15 mm of the depth) its
  // hidden part is visible, as in BOP's own datasets; the masks overlap ...
  EXPECT_EQ(label_dataset(options()).images_bop19, 1);
  EXPECT_EQ(read_image(scene_.mask_visib(0, 1)).at<uint8_t>(20, 25), 255);
  EXPECT_EQ(read_image(scene_.mask_visib(0, 0)).at<uint8_t>(20, 25), 255);
  // ... and the partition on request gives the label file's instance map.
  LabelsDatasetOptions partition = options();
  partition.visibility = VisibilityMode::kPartition;
  partition.overwrite = true;
  EXPECT_EQ(label_dataset(partition).images_partition, 1);
  EXPECT_EQ(read_image(scene_.mask_visib(0, 1)).at<uint8_t>(20, 25), 0);
  EXPECT_EQ(read_image(scene_.mask_visib(0, 0)).at<uint8_t>(20, 25), 255);
}

TEST_F(LabelsHandMade, ClearErrors) {
  write_dataset_camera();
  write_split({{0, {instance_at(1, 0, 0, 500)}}, {1, {instance_at(2, 0, 0, 520)}}}, {camera_});

  std::string message = error_of([&] {
    LabelsDatasetOptions missing = options();
    missing.split = "no_such_split";
    DatasetLabeler{missing};
  });
  EXPECT_NE(message.find("no_such_split"), std::string::npos) << message;

  // Unknown obj_id: names the file, image, instance, the id and the ids there are.
  write_scene_gt(scene_.scene_gt(), {{0, {instance_at(1, 0, 0, 500)}},
                                     {1, {instance_at(1, 0, 0, 500), instance_at(9, 0, 0, 500)}}});
  message = error_of([&] { DatasetLabeler{options()}; });
  for (const char* part : {"scene_gt.json", "im_id 1", "instance 1", "obj_id", "9", "1, 2, 3"}) {
    EXPECT_NE(message.find(part), std::string::npos) << part << ": " << message;
  }
  const Outcome cli = run_cli("labels --dataset " + (dir_ / "data").string() + " --split test");
  EXPECT_EQ(cli.exit_code, 2);
  EXPECT_NE(cli.output.find("obj_id"), std::string::npos) << cli.output;

  // An im_id without camera.
  write_split({{0, {instance_at(1, 0, 0, 500)}}}, {camera_});
  write_scene_gt(scene_.scene_gt(),
                 {{0, {instance_at(1, 0, 0, 500)}}, {5, {instance_at(1, 0, 0, 500)}}});
  message = error_of([&] { DatasetLabeler{options()}; });
  EXPECT_NE(message.find("scene_camera.json"), std::string::npos) << message;
  EXPECT_NE(message.find("im_id 5"), std::string::npos) << message;

  // Missing scene_camera.json.
  fs::remove(scene_.scene_camera());
  message = error_of([&] { DatasetLabeler{options()}; });
  EXPECT_NE(message.find("000003/scene_camera.json"), std::string::npos) << message;
  EXPECT_NE(message.find("no such file"), std::string::npos) << message;

  // No image size: no rgb/, gray/, depth/ image and no camera.json.
  write_split({{0, {instance_at(1, 0, 0, 500)}}}, {camera_});
  fs::remove(dir_ / "data" / "camera.json");
  message = error_of([&] { DatasetLabeler{options()}; });
  EXPECT_NE(message.find("camera.json"), std::string::npos) << message;
  EXPECT_NE(message.find("image size"), std::string::npos) << message;

  // A depth PNG of another size than the rgb image: named, and the scene stays resumable.
  write_dataset_camera();
  write_new_image(scene_.rgb(0), cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 0, 0)));
  write_new_image(scene_.depth(0), cv::Mat(10, 10, CV_16UC1, cv::Scalar(5000)));
  DatasetLabeler labeler(options());
  message = error_of([&] { labeler.run(); });
  EXPECT_NE(message.find("depth/000000.png"), std::string::npos) << message;
  EXPECT_NE(message.find("64 x 48"), std::string::npos) << message;
  EXPECT_TRUE(fs::exists(scene_.dir / ".rdpn-labels-partial"));

  // Options.
  EXPECT_NE(error_of([] { parse_visibility_mode("bop18", "--visibility"); }).find("bop19"),
            std::string::npos);
  const Outcome bad_mode = run_cli("labels --dataset " + (dir_ / "data").string() +
                                   " --split test --visibility sometimes");
  EXPECT_EQ(bad_mode.exit_code, 2);
  EXPECT_NE(bad_mode.output.find("--visibility"), std::string::npos) << bad_mode.output;
}

// --- the pieces ----------------------------------------------------------------------------

TEST(LabelsGtInfo, EqualsComputeGtInfoAndVisibleMasks) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_box(70, 50, 30), 8));
  db.add(test::make_model(2, test::make_uv_sphere(35, 32, 16), 8));
  const LabelRenderer renderer(db);
  Intrinsics camera = Intrinsics::lmo();
  // Overlapping, and one instance partly outside the image.
  std::vector<GtInstance> gt = {instance_at(1, 0, 0, 600), instance_at(2, 20, 10, 650),
                                instance_at(1, -390, 0, 700), instance_at(2, 0, 0, 400)};
  gt[0].cam_from_obj.R = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const RenderedFrame frame = renderer.render(camera, gt);
  const std::vector<cv::Mat> expected_masks = visible_masks(frame.labels, 4);
  const std::vector<cv::Mat> masks = partition_masks(frame.labels, 4);
  const std::vector<GtInfo> expected = compute_gt_info(frame, frame.labels.depth_mm);
  const std::vector<GtInfo> info = frame_gt_info(frame, masks, frame.labels.depth_mm);
  ASSERT_EQ(info.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(cv::countNonZero(masks[i] != expected_masks[i]), 0) << i;
    EXPECT_EQ(info[i].bbox_obj, expected[i].bbox_obj) << i;
    EXPECT_EQ(info[i].bbox_visib, expected[i].bbox_visib) << i;
    EXPECT_EQ(info[i].px_count_all, expected[i].px_count_all) << i;
    EXPECT_EQ(info[i].px_count_valid, expected[i].px_count_valid) << i;
    EXPECT_EQ(info[i].px_count_visib, expected[i].px_count_visib) << i;
    EXPECT_EQ(info[i].visib_fract, expected[i].visib_fract) << i;
  }
  EXPECT_GT(info[2].px_count_all, info[2].px_count_valid) << "instance 2 is truncated";
}

TEST(LabelsDepth, MeasuredDepthReadsWhatTheRenderedDepthReadsBackAs) {
  const fs::path dir = test::fresh_temp_dir();
  std::vector<float> rendered = {0.0f, 500.04f, 1234.56f, 0.0f};
  write_image(dir / "d.png", depth_to_png16(rendered, 2, 2, 0.1, "test"));
  const std::vector<float> measured = read_measured_depth(dir / "d.png", 0.1, 2, 2);
  EXPECT_EQ(measured[1], static_cast<float>(5000) * 0.1f);
  // The rendered depth read back without a file: bit for bit the PNG's.
  std::vector<float> read_back;
  depth_as_read_back(rendered, 0.1, read_back);
  ASSERT_EQ(read_back.size(), measured.size());
  for (size_t i = 0; i < measured.size(); ++i) EXPECT_EQ(read_back[i], measured[i]) << i;
  EXPECT_NE(read_back[2], rendered[2]) << "quantised to 0.1 mm";
  const std::string message = error_of([&] { read_measured_depth(dir / "d.png", 0.1, 3, 2); });
  EXPECT_NE(message.find("d.png"), std::string::npos) << message;
  write_image(dir / "rgb.png", cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_NE(error_of([&] { read_measured_depth(dir / "rgb.png", 0.1, 2, 2); }).find("uint16"),
            std::string::npos);
}

TEST(LabelsEncoders, MaskPngsDecodeToTheSamePixels) {
  const fs::path dir = test::fresh_temp_dir();
  uint32_t state = 12345;
  auto next = [&]() { return state = state * 1664525u + 1013904223u; };
  for (int trial = 0; trial < 60; ++trial) {
    const int width = 1 + static_cast<int>(next() % 300),
              height = 1 + static_cast<int>(next() % 40);
    cv::Mat mask(height, width, CV_8UC1, cv::Scalar(0));
    const int mode = trial % 4;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        uint8_t value = 0;
        if (mode == 1) value = 255;
        if (mode == 2) value = ((u / 13 + v / 5) % 3 == 0) ? 255 : 0;  // blocks
        if (mode == 3) value = static_cast<uint8_t>(next() >> 24);     // noise: OpenCV's encoder
        mask.at<uint8_t>(v, u) = value;
      }
    }
    const cv::Mat view = width > 2 ? mask(cv::Rect(1, 0, width - 2, height)) : mask;
    write_image(dir / "m.png", view);
    const cv::Mat back = read_image(dir / "m.png");
    ASSERT_EQ(back.type(), CV_8UC1) << trial;
    ASSERT_EQ(back.size(), view.size()) << trial;
    ASSERT_EQ(cv::countNonZero(back != view), 0) << trial;
  }
}

TEST(LabelsEncoders, LabelFilesReadBackExactly) {
  const fs::path dir = test::fresh_temp_dir();
  uint32_t state = 777;
  auto next = [&]() { return state = state * 1664525u + 1013904223u; };
  for (int trial = 0; trial < 24; ++trial) {
    LabelImage labels;
    labels.resize(1 + static_cast<int>(next() % 90), 1 + static_cast<int>(next() % 70));
    const int mode = trial % 3;
    for (size_t p = 0; p < labels.pixel_count(); ++p) {
      auto value = [&]() -> uint32_t {
        if (mode == 0) return next();                       // incompressible: stored chunks
        if (mode == 1) return (next() % 16) ? 0u : next();  // sparse
        return (p / 37) % 2 ? 0x43fa0000u : 0u;             // long runs
      };
      labels.instance[p] = value();
      labels.region[p] = value();
      for (std::vector<float>* map : {&labels.depth_mm, &labels.obj_x, &labels.obj_y, &labels.obj_z,
                                      &labels.res_x, &labels.res_y, &labels.res_z}) {
        const uint32_t bits = value();
        std::memcpy(&(*map)[p], &bits, 4);
      }
    }
    write_label_exr(dir / "l.exr", labels);
    EXPECT_TRUE(labels_equal(read_label_exr(dir / "l.exr"), labels)) << trial;
  }
}

/// Bytes of a single-part scanline EXR up to the end of its header (after the null byte).
size_t exr_header_size(const std::string& bytes) {
  size_t at = 8;
  while (at < bytes.size() && bytes[at] != '\0') {
    at += std::strlen(bytes.c_str() + at) + 1;  // name
    at += std::strlen(bytes.c_str() + at) + 1;  // type
    int32_t size = 0;
    std::memcpy(&size, bytes.data() + at, 4);
    at += 4 + static_cast<size_t>(size);
  }
  return at + 1;
}

TEST(LabelsEncoders, LabelFileHeaderIsOpenExrsOwn) {
  const fs::path dir = test::fresh_temp_dir();
  LabelImage labels;
  labels.resize(37, 21);
  labels.instance[5] = 2;
  labels.depth_mm[5] = 812.5f;
  write_label_exr(dir / "ours.exr", labels);
  {
    Imf::Header header(labels.width, labels.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const std::array<std::pair<const char*, Imf::PixelType>, 9> channels = {{
        {"instance", Imf::UINT},
        {"depth", Imf::FLOAT},
        {"obj.X", Imf::FLOAT},
        {"obj.Y", Imf::FLOAT},
        {"obj.Z", Imf::FLOAT},
        {"region", Imf::UINT},
        {"residual.X", Imf::FLOAT},
        {"residual.Y", Imf::FLOAT},
        {"residual.Z", Imf::FLOAT},
    }};
    for (const auto& [name, type] : channels) header.channels().insert(name, Imf::Channel(type));
    Imf::OutputFile out((dir / "openexr.exr").c_str(), header);  // no pixels needed
  }
  const std::string ours = read_bytes(dir / "ours.exr");
  const std::string theirs = read_bytes(dir / "openexr.exr");
  const size_t size = exr_header_size(theirs);
  ASSERT_GT(size, 400u);
  EXPECT_EQ(ours.substr(0, size), theirs.substr(0, size));
  EXPECT_EQ(exr_header_size(ours), size);
  // 21 lines: two ZIP chunks (16 + 5 lines) after the offset table.
  uint64_t first = 0;
  std::memcpy(&first, ours.data() + size, 8);
  EXPECT_EQ(first, size + 2 * 8);
}

}  // namespace
}  // namespace rdpn
