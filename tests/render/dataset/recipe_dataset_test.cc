// Recipe datasets (recipe_dataset.h) end to end on small analytic models and tiny images:
// byte-identical output across thread counts, shard splits and scene ranges; a run killed with
// SIGKILL and resumed gives the bytes of an uninterrupted one; scenes follow the recipe (counts,
// resting bodies, cameras on the shell, upright and flying modes); noise-free output passes
// `rdpn-render verify`; the contact sheet; and the LM-O recipe's physics (skips without LM-O).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "render/dataset/recipe_dataset.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/models/object_db.h"
#include "render/scene/recipe_reader.h"
#include "render/util/atomic_file.h"
#include "render/util/file_lock.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"
#include "tests/render/test_process.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

using test::read_tree;

void expect_same_tree(const fs::path& a, const fs::path& b) {
  const auto ta = read_tree(a), tb = read_tree(b);
  EXPECT_EQ(ta.size(), tb.size()) << a << " vs " << b;
  for (const auto& [path, bytes] : ta) {
    ASSERT_TRUE(tb.count(path)) << path << " missing in " << b;
    EXPECT_TRUE(bytes == tb.at(path)) << path << " differs: " << a << " vs " << b;
  }
}

int run(const std::string& arguments) {
  return std::system(
      (test::render_binary().string() + " " + arguments + " > /dev/null 2>&1").c_str());
}

// Tiny images, few bodies: a scene takes a fraction of a second.
const char* kRecipe = R"(seed: 5
split: train_pbr
scenes: 4
views: 2
targets: {models: models, per_scene: [2, 3]}
distractors: {shapes_per_scene: [1, 2], shape_size_mm: [30, 60]}
placement:
  mode: physics
  room: {size_mm: 1500, wall_height_mm: 800}
  physics: {drop_area_mm: 150, drop_height_mm: [30, 200], max_time_s: 3}
camera:
  intrinsics: lmo
  image_size: [64, 48]
  radius_mm: [400, 700]
  elevation_deg: [20, 80]
  min_distance_mm: 150
lights:
  area: {count: 1, height_mm: [700, 800]}
  point: {count: 1, radius_mm: [500, 700]}
render: {spp: 2}
sensor:
  depth: {model: structured_light, random_dropout: 0.05}
  color: {noise_sigma: [0, 2], blur_sigma_px: [0, 0.5], jpeg_quality: [85, 95]}
)";

class RecipeDataset : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_temp_dir();
    ObjectDb db;
    db.add(test::make_model(1, test::make_box(60, 40, 30), 8));
    db.add(test::make_model(2, test::make_uv_sphere(25, 24, 12), 8));
    db.add(test::make_model(3, test::make_box(90, 30, 30), 8));
    db.save(dir_ / "models");
    write_recipe(kRecipe);
  }
  void write_recipe(const std::string& text, const std::string& name = "r.yaml") const {
    std::ofstream(dir_ / name) << text;
  }
  std::string scenes(const fs::path& out, const std::string& extra) const {
    return "scenes --recipe " + (dir_ / "r.yaml").string() + " --out " + out.string() + " " + extra;
  }
  Recipe recipe() const { return load_recipe(dir_ / "r.yaml"); }
  fs::path dir_;
};

TEST_F(RecipeDataset, ByteIdenticalAcrossThreadsShardsAndRanges) {
  ASSERT_EQ(run(scenes(dir_ / "one", "--threads 1")), 0);
  ASSERT_EQ(run(scenes(dir_ / "two", "--threads 2")), 0);
  for (const char* shard : {"0/3", "1/3", "2/3"}) {
    ASSERT_EQ(run(scenes(dir_ / "shards", std::string("--threads 2 --shard ") + shard)), 0);
  }
  ASSERT_EQ(run(scenes(dir_ / "ranges", "--scenes 2:3")), 0);
  ASSERT_EQ(run(scenes(dir_ / "ranges", "--scenes 0:1 --threads 1")), 0);
  const fs::path scene = dir_ / "one" / "train_pbr" / "000003";
  for (const char* file : {"scene_gt.json", "scene_camera.json", "scene_gt_info.json",
                           "rgb/000001.png", "depth/000001.png", "mask/000001_000000.png",
                           "mask_visib/000000_000000.png", "labels/000000.exr"}) {
    EXPECT_TRUE(fs::exists(scene / file)) << file;
  }
  EXPECT_TRUE(fs::exists(dir_ / "one" / "models" / "models_info.json"));
  EXPECT_TRUE(fs::exists(dir_ / "one" / "camera.json"));
  expect_same_tree(dir_ / "one", dir_ / "two");
  expect_same_tree(dir_ / "one", dir_ / "shards");
  expect_same_tree(dir_ / "one", dir_ / "ranges");
  // Another seed, other scenes.
  ASSERT_EQ(run(scenes(dir_ / "seed", "--scenes 0 --seed 6")), 0);
  EXPECT_NE(read_tree(dir_ / "seed").at("train_pbr/000000/scene_gt.json"),
            read_tree(dir_ / "one").at("train_pbr/000000/scene_gt.json"));
}

TEST_F(RecipeDataset, KilledRunResumedGivesTheSameBytes) {
  write_recipe(
      std::string(kRecipe).replace(std::string(kRecipe).find("scenes: 4"), 9, "scenes: 8"));
  const fs::path out = dir_ / "killed";
  const std::string binary = test::render_binary().string();
  const std::string recipe_file = (dir_ / "r.yaml").string();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(binary.c_str(), binary.c_str(), "scenes", "--recipe", recipe_file.c_str(), "--out",
            out.c_str(), "--threads", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill it (SIGKILL: no clean-up) as soon as its first scene is complete.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(out / "train_pbr" / "000000") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  int complete = 0;
  for (int s = 0; s < 8; ++s) complete += fs::exists(out / "train_pbr" / zero_padded6(s)) ? 1 : 0;
  EXPECT_GE(complete, 1);
  EXPECT_LT(complete, 8) << "the run finished before it could be killed";
  ASSERT_EQ(run(scenes(out, "--threads 2")), 0);  // resume
  ASSERT_EQ(run(scenes(dir_ / "straight", "--threads 2")), 0);
  expect_same_tree(dir_ / "straight", out);
}

/// Every file a complete scene folder holds for each frame of its scene_gt.json, missing ones.
std::vector<std::string> missing_frame_files(const fs::path& scene_dir) {
  std::vector<std::string> missing;
  const ScenePaths paths{scene_dir};
  for (const fs::path& file : {paths.scene_gt(), paths.scene_camera(), paths.scene_gt_info()}) {
    if (!fs::exists(file)) missing.push_back(file.string());
  }
  if (!fs::exists(paths.scene_gt())) return missing;
  for (const auto& [im_id, gt] : read_scene_gt(paths.scene_gt())) {
    std::vector<fs::path> files = {paths.rgb(im_id), paths.depth(im_id), paths.labels(im_id)};
    for (int g = 0; g < static_cast<int>(gt.size()); ++g) {
      files.push_back(paths.mask(im_id, g));
      files.push_back(paths.mask_visib(im_id, g));
    }
    for (const fs::path& file : files) {
      if (!fs::exists(file)) missing.push_back(file.string());
    }
  }
  return missing;
}

TEST_F(RecipeDataset, KilledAtRandomPointsAndResumedGivesTheSameBytes) {
  write_recipe(
      std::string(kRecipe).replace(std::string(kRecipe).find("scenes: 4"), 9, "scenes: 8"));
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(run(scenes(dir_ / "straight", "--threads 2")), 0);
  const auto straight = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - start);
  // Six runs into one folder, each killed at a random point of the first third of what an
  // uninterrupted run takes (a fixed seed: the same points every time), each resuming what the one
  // before left.
  const fs::path out = dir_ / "killed";
  const std::vector<std::string> arguments = {
      "scenes", "--recipe", (dir_ / "r.yaml").string(), "--out", out.string(), "--threads", "2"};
  std::mt19937 random(7);
  // Points within the first third: the first two runs are killed whatever the machine's load.
  std::uniform_int_distribution<int64_t> point(0, straight.count() / 3);
  int killed = 0;
  for (int attempt = 0; attempt < 6; ++attempt) {
    killed += test::run_render_killed_after(arguments, std::chrono::milliseconds(point(random)));
    // Whatever a kill left: a scene folder that exists has every file of every frame.
    for (int s = 0; s < 8; ++s) {
      const fs::path scene = out / "train_pbr" / zero_padded6(s);
      if (fs::exists(scene)) {
        EXPECT_EQ(missing_frame_files(scene), std::vector<std::string>{});
      }
    }
  }
  EXPECT_GE(killed, 2) << "too few runs were killed before they finished";
  ASSERT_EQ(run(scenes(out, "--threads 1")), 0);  // the last resume
  expect_same_tree(dir_ / "straight", out);
}

TEST_F(RecipeDataset, ScenesFollowTheRecipe) {
  const Recipe r = recipe();
  const RecipeRenderer renderer(r);
  for (int scene_id = 0; scene_id < 3; ++scene_id) {
    SCOPED_TRACE("scene " + std::to_string(scene_id));
    const RecipeScene scene = renderer.sample_scene(scene_id);
    EXPECT_GE(scene.obj_ids.size(), 1u);
    EXPECT_LE(scene.obj_ids.size(), 3u);
    EXPECT_LE(scene.placement.resting.max_penetration_mm, 1.0);
    EXPECT_GE(scene.placement.resting.lowest_z_mm, -1.0);
    EXPECT_EQ(scene.placement.resting.outside_room_mm, 0);
    ASSERT_GE(scene.extras.size(), 5u + 1u);  // floor, 4 walls, >= 1 shape
    ASSERT_EQ(scene.cam_from_world.size(), 2u);
    for (const Pose& cam_from_world : scene.cam_from_world) {
      const Eigen::Vector3d centre = cam_from_world.inverse().t_mm;  // shell centre: the origin
      EXPECT_GE(centre.norm(), r.camera.radius_mm.min - 1e-6);
      EXPECT_LE(centre.norm(), r.camera.radius_mm.max + 1e-6);
      const double elevation = std::asin(centre.z() / centre.norm()) * 180 / M_PI;
      EXPECT_GE(elevation, r.camera.elevation_deg.min - 1e-6);
      EXPECT_LE(elevation, r.camera.elevation_deg.max + 1e-6);
      // Looking at the objects: the drop area lies ahead of the camera.
      EXPECT_GT(cam_from_world.apply(Eigen::Vector3d::Zero()).z(), 0);
    }
    const RenderedFrame frame = renderer.render_labels(scene, 0);
    int labelled = 0;
    for (uint32_t id : frame.labels.instance) labelled += id != 0 ? 1 : 0;
    EXPECT_GT(labelled, 0) << "no target in view";
  }
}

TEST_F(RecipeDataset, UprightAndFlyingModes) {
  Recipe r = recipe();
  r.placement.mode = PlacementMode::kUpright;
  r.placement.upright.table_height_mm = 500;
  r.placement.upright.min_spacing_mm = 15;
  r.targets.per_scene = {3, 3};
  const RecipeRenderer upright(r);
  const RecipeScene scene = upright.sample_scene(0);
  ASSERT_EQ(scene.obj_ids.size(), 3u);
  for (size_t i = 0; i < scene.obj_ids.size(); ++i) {
    const Pose& pose = scene.world_from_obj[i];
    EXPECT_NEAR((pose.R.col(2) - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);  // object +z up
    double lowest = 1e300;
    for (const Eigen::Vector3f& v : upright.targets().at(scene.obj_ids[i]).mesh.vertices_mm) {
      lowest = std::min(lowest, pose.apply(v.cast<double>()).z());
    }
    EXPECT_NEAR(lowest, 500, 1e-9);  // standing on the table top
    for (size_t j = 0; j < i; ++j) {
      EXPECT_GT((pose.t_mm - scene.world_from_obj[j].t_mm).head<2>().norm(), 15);
    }
  }
  r.placement.mode = PlacementMode::kFlying;
  r.placement.room.enabled = false;
  r.camera.elevation_deg = {-90, 90};
  const RecipeRenderer flying(r);
  const RecipeScene floating = flying.sample_scene(0);
  EXPECT_EQ(floating.placement.surfaces.size(), 0u);
  for (const SceneExtra& extra : floating.extras) EXPECT_NE(extra.mesh, -1);
  EXPECT_EQ(floating.obj_ids.size(), 3u);
}

TEST_F(RecipeDataset, NoiseFreeOutputPassesVerifyAndNoiseStaysOutOfTheLabels) {
  std::string text = kRecipe;
  text.replace(text.find("scenes: 4"), 9, "scenes: 2");
  const size_t sensor = text.find("sensor:");
  write_recipe(text.substr(0, sensor) + "sensor: {depth: none}\n", "clean.yaml");
  ASSERT_EQ(run("scenes --recipe " + (dir_ / "clean.yaml").string() + " --out " +
                (dir_ / "clean").string()),
            0);
  EXPECT_EQ(run("verify --dataset " + (dir_ / "clean").string() + " --split train_pbr"), 0);
  // With depth noise, the PNG depth is noisy and the label file keeps the clean depth.
  ASSERT_EQ(run(scenes(dir_ / "noisy", "--scenes 0:1")), 0);
  const ScenePaths clean{dir_ / "clean" / "train_pbr" / "000000"};
  const ScenePaths noisy{dir_ / "noisy" / "train_pbr" / "000000"};
  const LabelImage a = read_label_exr(clean.labels(0)), b = read_label_exr(noisy.labels(0));
  EXPECT_EQ(a.depth_mm, b.depth_mm);
  const std::vector<float> png = read_depth_mm(noisy.depth(0), 0.1, 64, 48);
  int differ = 0;
  for (size_t i = 0; i < png.size(); ++i) {
    differ += b.depth_mm[i] > 0 && std::abs(png[i] - b.depth_mm[i]) > 0.1f;
  }
  EXPECT_GT(differ, 20);
}

// Label file version 4 (the default; version 3's depth rule, the object coordinates predicted from
// depth and pose) keeps version 2's depth bit for bit inside the union of the instances'
// silhouettes (mask/, OpenCV pixel centres) and 0 outside, where the floor, the walls and the
// distractors are; every other map is version 2's, bit for bit.
TEST_F(RecipeDataset, DefaultVersionKeepsTheDepthInsideTheSilhouettesAndEveryOtherMap) {
  std::string text = kRecipe;
  text.replace(text.find("scenes: 4"), 9, "scenes: 2");
  const std::string spp = "render: {spp: 2}";
  write_recipe(
      std::string(text).replace(text.find(spp), spp.size(), "render: {spp: 2, label_version: 2}"),
      "v2.yaml");
  ASSERT_EQ(run(scenes(dir_ / "v3", "")), 0);
  ASSERT_EQ(
      run("scenes --recipe " + (dir_ / "v2.yaml").string() + " --out " + (dir_ / "v2").string()),
      0);
  size_t kept_background = 0, dropped = 0, frames = 0;
  for (int scene = 0; scene < 2; ++scene) {
    const ScenePaths v2{dir_ / "v2" / "train_pbr" / zero_padded6(scene)};
    const ScenePaths v3{dir_ / "v3" / "train_pbr" / zero_padded6(scene)};
    const auto gt = read_scene_gt(v3.scene_gt());
    for (const auto& [im_id, instances] : gt) {
      ASSERT_EQ(label_file_format(v3.labels(im_id)), LabelFormat::kPredicted);
      const LabelImage a = read_label_exr(v2.labels(im_id)), b = read_label_exr(v3.labels(im_id));
      ASSERT_TRUE(b.has_size(64, 48));
      std::vector<uint8_t> inside(b.pixel_count(), 0);
      for (size_t g = 0; g < instances.size(); ++g) {
        const cv::Mat mask = read_image(v3.mask(im_id, static_cast<int>(g)));
        for (size_t i = 0; i < inside.size(); ++i) inside[i] |= mask.data[i] != 0;
      }
      EXPECT_EQ(a.instance, b.instance);
      EXPECT_EQ(a.region, b.region);
      for (const auto& [x, y] : {std::pair{&a.obj_x, &b.obj_x}, std::pair{&a.obj_y, &b.obj_y},
                                 std::pair{&a.obj_z, &b.obj_z}}) {
        ASSERT_EQ(std::memcmp(x->data(), y->data(), 4 * x->size()), 0) << v3.labels(im_id);
      }
      for (size_t i = 0; i < inside.size(); ++i) {
        const float expected = inside[i] ? a.depth_mm[i] : 0.0f;
        ASSERT_EQ(std::memcmp(&b.depth_mm[i], &expected, 4), 0)
            << v3.labels(im_id) << " pixel " << i << ": " << b.depth_mm[i] << " vs " << expected;
        kept_background += inside[i] && a.instance[i] == 0;
        dropped += !inside[i] && a.depth_mm[i] > 0;
      }
      ++frames;
    }
  }
  EXPECT_EQ(frames, 4u);
  EXPECT_GT(dropped, 1000u) << "no floor or wall depth was dropped: the test shows nothing";
  std::cout << "version 4: " << dropped << " background depths dropped, " << kept_background
            << " kept where geometry hides an instance\n";
}

// Two runs on one folder: a scene whose lock another run holds is left to it, untouched, and a
// later run completes it with the same bytes as a run alone.
TEST_F(RecipeDataset, ScenesAnotherRunHoldsAreLeftToIt) {
  ASSERT_EQ(run(scenes(dir_ / "alone", "--scenes 0:1")), 0);
  const fs::path split = dir_ / "shared" / "train_pbr";
  fs::create_directories(split);
  RecipeRunOptions options;
  options.dataset_dir = dir_ / "shared";
  options.first_scene = 0;
  options.last_scene = 1;
  {
    const std::optional<FileLock> other_run = FileLock::try_lock(scene_lock_file(split, 1));
    ASSERT_TRUE(other_run.has_value());
    const DatasetRunSummary summary = render_recipe_dataset(recipe(), options);
    EXPECT_EQ(summary.scenes_rendered, 1);
    EXPECT_EQ(summary.scenes_busy, 1);
    EXPECT_FALSE(fs::exists(split / "000001"));
    EXPECT_FALSE(fs::exists(split / ".tmp-000001"));
  }
  const DatasetRunSummary second = render_recipe_dataset(recipe(), options);
  EXPECT_EQ(second.scenes_rendered, 1);
  EXPECT_EQ(second.scenes_skipped, 1);
  EXPECT_FALSE(fs::exists(scene_lock_file(split, 1))) << "a lock file outlived its run";
  expect_same_tree(dir_ / "alone", dir_ / "shared");
}

TEST_F(RecipeDataset, ContactSheetHasARowPerFrame) {
  ASSERT_EQ(run(scenes(dir_ / "data", "--scenes 0:1")), 0);
  const fs::path sheet = dir_ / "sheet.png";
  ASSERT_EQ(run("preview --dataset " + (dir_ / "data").string() +
                " --split train_pbr --images 3 --width 64 --out " + sheet.string()),
            0);
  const cv::Mat image = read_image(sheet);
  EXPECT_EQ(image.cols, 4 * 64);
  EXPECT_EQ(image.rows, 3 * 48);
  EXPECT_NE(run("preview --dataset " + (dir_ / "data").string() + " --split nope --out " +
                sheet.string()),
            0);
}

TEST_F(RecipeDataset, ContactSheetNamesTheImageOfTheWrongSize) {
  ASSERT_EQ(run(scenes(dir_ / "data", "--scenes 0")), 0);
  ScenePaths paths{dir_ / "data" / "train_pbr" / "000000"};
  write_image(paths.rgb(0), cv::Mat(30, 40, CV_8UC3, cv::Scalar(1, 2, 3)));
  const std::string log = (dir_ / "log.txt").string();
  const int code = std::system((test::render_binary().string() + " preview --dataset " +
                                (dir_ / "data").string() + " --split train_pbr --out " +
                                (dir_ / "sheet.png").string() + " > " + log + " 2>&1")
                                   .c_str());
  EXPECT_NE(code, 0);
  const std::string message = read_file(log);
  // The RGB image is named, with what was expected and found; the depth file is not blamed.
  for (const char* part : {"rgb/000000.png", "64 x 48", "40 x 30"}) {
    EXPECT_NE(message.find(part), std::string::npos) << part << ": " << message;
  }
  EXPECT_EQ(message.find("depth/000000.png"), std::string::npos) << message;
}

TEST_F(RecipeDataset, BadRecipesAndOptionsAreClearErrors) {
  write_recipe("targets: {models: models}\ncamera: {radius_mm: [5, 1]}\n", "bad.yaml");
  const std::string log = (dir_ / "log.txt").string();
  const std::string base =
      test::render_binary().string() + " scenes --out " + (dir_ / "o").string();
  EXPECT_NE(
      std::system(
          (base + " --recipe " + (dir_ / "bad.yaml").string() + " > " + log + " 2>&1").c_str()),
      0);
  std::ifstream in(log);
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(message.find("bad.yaml"), std::string::npos) << message;
  EXPECT_NE(message.find("camera.radius_mm"), std::string::npos) << message;
  EXPECT_NE(run(scenes(dir_ / "o", "--shard 3/3")), 0);
  EXPECT_NE(run(scenes(dir_ / "o", "--scenes 2:9")), 0);
  EXPECT_NE(run(scenes(dir_ / "o", "--views 3")), 0);
  EXPECT_FALSE(fs::exists(dir_ / "o" / "train_pbr" / "000000"));
}

TEST(RecipeLmo, LmoPbrScenesRestWithoutInterpenetration) {
  RDPN_SKIP_WITHOUT_LMO();
  const Recipe r = load_recipe(test::source_dir() / "scenes" / "lmo_pbr.yaml");
  const RecipeRenderer renderer(r);
  const RecipeScene scene = renderer.sample_scene(0);
  EXPECT_GE(scene.obj_ids.size(), 7u);
  EXPECT_LE(scene.placement.resting.max_penetration_mm, 1.0);
  EXPECT_GE(scene.placement.resting.lowest_z_mm, -1.0);
  EXPECT_EQ(scene.placement.resting.outside_room_mm, 0);
  EXPECT_EQ(scene.cam_from_world.size(), 25u);
}

}  // namespace
}  // namespace rdpn
