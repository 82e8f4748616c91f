#include "render/io/bop_io.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/json_io.h"
#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::write_text;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

Pose random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::Quaterniond q(unit(rng), unit(rng), unit(rng), unit(rng));
  q.normalize();
  Pose pose;
  pose.R = q.toRotationMatrix();
  pose.t_mm = {unit(rng) * 300.0, unit(rng) * 300.0, 800.0 + unit(rng) * 500.0};
  return pose;
}

/// A valid scene_gt.json with one image (im_id 3) and two instances; `instance1` replaces the
/// second instance's JSON.
json scene_gt_with_second_instance(const json& instance1) {
  const json good = {
      {"cam_R_m2c", {1, 0, 0, 0, 1, 0, 0, 0, 1}}, {"cam_t_m2c", {1.5, -2.5, 900}}, {"obj_id", 5}};
  return json{{"3", json::array({good, instance1})}};
}

// --- round trips ---------------------------------------------------------------------------

TEST(BopIoRoundTrip, SceneGtIsExact) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt.json";
  std::mt19937 rng(7);
  SceneGt gt;
  for (int im_id : {0, 2, 10, 999}) {
    for (int i = 0; i < 3; ++i) gt[im_id].push_back({1 + i * 4, random_pose(rng)});
  }
  gt[5] = {};  // an image without instances stays in the file
  write_scene_gt(file, gt);
  const SceneGt back = read_scene_gt(file);
  ASSERT_EQ(back.size(), gt.size());
  for (const auto& [im_id, instances] : gt) {
    ASSERT_EQ(back.at(im_id).size(), instances.size()) << im_id;
    for (size_t i = 0; i < instances.size(); ++i) {
      EXPECT_EQ(back.at(im_id)[i].obj_id, instances[i].obj_id);
      EXPECT_EQ(back.at(im_id)[i].cam_from_obj.R, instances[i].cam_from_obj.R);  // exact
      EXPECT_EQ(back.at(im_id)[i].cam_from_obj.t_mm, instances[i].cam_from_obj.t_mm);
    }
  }
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));
}

TEST(BopIoRoundTrip, SceneGtLayoutIsBopStyle) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt.json";
  SceneGt gt;
  gt[10].push_back({2, Pose{}});
  gt[2].push_back({1, Pose{Eigen::Matrix3d::Identity(), {0.5, -1.25, 1000.0}}});
  write_scene_gt(file, gt);
  EXPECT_EQ(read_file(file),
            "{\n"
            "  \"2\": [\n"
            "    {\"cam_R_m2c\":[1.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,1.0],"
            "\"cam_t_m2c\":[0.5,-1.25,1000.0],\"obj_id\":1}\n"
            "  ],\n"
            "  \"10\": [\n"
            "    {\"cam_R_m2c\":[1.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,1.0],"
            "\"cam_t_m2c\":[0.0,0.0,0.0],\"obj_id\":2}\n"
            "  ]\n"
            "}\n");
}

TEST(BopIoRoundTrip, SceneCameraIsExact) {
  const fs::path file = test::fresh_temp_dir() / "scene_camera.json";
  std::mt19937 rng(11);
  SceneCamera cameras;
  ImageCamera plain;
  plain.intrinsics = Intrinsics::lmo();
  plain.depth_scale = 0.1;
  cameras[0] = plain;
  ImageCamera moved = plain;
  moved.intrinsics.fx = 600.123456789;
  moved.depth_scale = 1.0;
  moved.has_cam_from_world = true;
  moved.cam_from_world = random_pose(rng);
  cameras[17] = moved;
  write_scene_camera(file, cameras);

  const SceneCamera back = read_scene_camera(file, 640, 480);
  ASSERT_EQ(back.size(), 2u);
  for (const auto& [im_id, camera] : cameras) {
    const ImageCamera& b = back.at(im_id);
    EXPECT_EQ(b.intrinsics.fx, camera.intrinsics.fx);
    EXPECT_EQ(b.intrinsics.fy, camera.intrinsics.fy);
    EXPECT_EQ(b.intrinsics.cx, camera.intrinsics.cx);
    EXPECT_EQ(b.intrinsics.cy, camera.intrinsics.cy);
    EXPECT_EQ(b.intrinsics.width, 640);
    EXPECT_EQ(b.intrinsics.height, 480);
    EXPECT_EQ(b.depth_scale, camera.depth_scale);
    EXPECT_EQ(b.has_cam_from_world, camera.has_cam_from_world);
    EXPECT_EQ(b.cam_from_world.R, camera.cam_from_world.R);
    EXPECT_EQ(b.cam_from_world.t_mm, camera.cam_from_world.t_mm);
  }
  const json raw = read_json(file);
  EXPECT_FALSE(raw["0"].contains("cam_R_w2c"));
  EXPECT_TRUE(raw["17"].contains("cam_t_w2c"));
}

TEST(BopIoRoundTrip, SceneGtInfoIsExact) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt_info.json";
  SceneGtInfo info;
  GtInfo seen;
  seen.bbox_obj = {388, 164, 34, 45};
  seen.bbox_visib = {401, 164, 20, 33};
  seen.px_count_all = 1127;
  seen.px_count_valid = 1105;
  seen.px_count_visib = 225;
  seen.visib_fract = 0.19964507542147295;
  GtInfo hidden;  // nothing visible: boxes (-1, -1, -1, -1)
  hidden.bbox_obj = {-20, 470, 30, 25};
  hidden.px_count_all = 400;
  info[3] = {seen, hidden};
  info[40] = {seen};
  write_scene_gt_info(file, info);
  const SceneGtInfo back = read_scene_gt_info(file);
  ASSERT_EQ(back.size(), 2u);
  for (const auto& [im_id, instances] : info) {
    ASSERT_EQ(back.at(im_id).size(), instances.size());
    for (size_t i = 0; i < instances.size(); ++i) {
      const GtInfo& a = instances[i];
      const GtInfo& b = back.at(im_id)[i];
      EXPECT_EQ(b.bbox_obj, a.bbox_obj);
      EXPECT_EQ(b.bbox_visib, a.bbox_visib);
      EXPECT_EQ(b.px_count_all, a.px_count_all);
      EXPECT_EQ(b.px_count_valid, a.px_count_valid);
      EXPECT_EQ(b.px_count_visib, a.px_count_visib);
      EXPECT_EQ(b.visib_fract, a.visib_fract);
    }
  }
  EXPECT_TRUE(contains(read_file(file), "\"visib_fract\":0.19964507542147295"));
}

TEST(BopIoRoundTrip, CameraJsonIsExact) {
  const fs::path file = test::fresh_temp_dir() / "camera.json";
  ImageCamera camera;
  camera.intrinsics = Intrinsics::lmo();
  camera.depth_scale = 0.1;
  write_camera_json(file, camera);
  const ImageCamera back = read_camera_json(file);
  EXPECT_EQ(back.intrinsics.fx, camera.intrinsics.fx);
  EXPECT_EQ(back.intrinsics.fy, camera.intrinsics.fy);
  EXPECT_EQ(back.intrinsics.cx, camera.intrinsics.cx);
  EXPECT_EQ(back.intrinsics.cy, camera.intrinsics.cy);
  EXPECT_EQ(back.intrinsics.width, 640);
  EXPECT_EQ(back.intrinsics.height, 480);
  EXPECT_EQ(back.depth_scale, 0.1);
  EXPECT_EQ(read_file(file),
            "{\n  \"cx\": 325.2611,\n  \"cy\": 242.04899,\n  \"depth_scale\": 0.1,\n"
            "  \"fx\": 572.4114,\n  \"fy\": 573.57043,\n  \"height\": 480,\n  \"width\": 640\n}\n");
}

// --- the real LM-O files -------------------------------------------------------------------

fs::path lmo_scene() {
  return test::lmo_dir() / "conformance" / "test" / "000002";
}

TEST(BopIoLmo, ReadsCameraJson) {
  RDPN_SKIP_WITHOUT_LMO();
  const ImageCamera camera = read_camera_json(test::lmo_dir() / "camera.json");
  const Intrinsics lmo = Intrinsics::lmo();
  EXPECT_EQ(camera.intrinsics.fx, lmo.fx);
  EXPECT_EQ(camera.intrinsics.fy, lmo.fy);
  EXPECT_EQ(camera.intrinsics.cx, lmo.cx);
  EXPECT_EQ(camera.intrinsics.cy, lmo.cy);
  EXPECT_EQ(camera.intrinsics.width, 640);
  EXPECT_EQ(camera.intrinsics.height, 480);
  EXPECT_EQ(camera.depth_scale, 1.0);
}

TEST(BopIoLmo, ReadsSceneGt) {
  RDPN_SKIP_WITHOUT_LMO();
  const SceneGt gt = read_scene_gt(ScenePaths{lmo_scene()}.scene_gt());
  EXPECT_EQ(gt.size(), 100u);
  size_t instances = 0;
  for (const auto& item : gt) instances += item.second.size();
  EXPECT_EQ(instances, 778u);
  ASSERT_TRUE(gt.count(3));
  const GtInstance& first = gt.at(3).at(0);
  EXPECT_EQ(first.obj_id, 1);
  EXPECT_EQ(first.cam_from_obj.t_mm[0], 161.68945982);
  EXPECT_EQ(first.cam_from_obj.t_mm[1], -113.74032768);
  EXPECT_EQ(first.cam_from_obj.t_mm[2], 1112.83112737);
  EXPECT_EQ(first.cam_from_obj.R(0, 0), 0.87547542);
  EXPECT_EQ(first.cam_from_obj.R(0, 1), 0.47867615);  // row-major: second element is R(0, 1)
  EXPECT_EQ(first.cam_from_obj.R(1, 0), 0.3746311);
  EXPECT_EQ(first.cam_from_obj.R(2, 2), -0.84552592);
  EXPECT_EQ(gt.at(3).at(1).obj_id, 5);
}

TEST(BopIoLmo, ReadsSceneCameraAndGtInfo) {
  RDPN_SKIP_WITHOUT_LMO();
  const ScenePaths paths{lmo_scene()};
  const SceneCamera cameras = read_scene_camera(paths.scene_camera(), 640, 480);
  EXPECT_EQ(cameras.size(), 100u);
  const Intrinsics lmo = Intrinsics::lmo();
  for (const auto& [im_id, camera] : cameras) {
    EXPECT_EQ(camera.depth_scale, 1.0) << im_id;
    EXPECT_EQ(camera.intrinsics.fx, lmo.fx) << im_id;
    EXPECT_EQ(camera.intrinsics.cy, lmo.cy) << im_id;
  }

  const SceneGtInfo info = read_scene_gt_info(paths.scene_gt_info());
  const SceneGt gt = read_scene_gt(paths.scene_gt());
  ASSERT_EQ(info.size(), gt.size());
  for (const auto& [im_id, instances] : gt) {
    EXPECT_EQ(info.at(im_id).size(), instances.size()) << im_id;
  }
  const GtInfo& first = info.at(3).at(0);
  EXPECT_EQ(first.bbox_obj, (std::array<int, 4>{388, 164, 34, 45}));
  EXPECT_EQ(first.bbox_visib, (std::array<int, 4>{401, 164, 20, 33}));
  EXPECT_EQ(first.px_count_all, 1127);
  EXPECT_EQ(first.px_count_valid, 1105);
  EXPECT_EQ(first.px_count_visib, 225);
  EXPECT_EQ(first.visib_fract, 0.19964507542147295);
}

TEST(BopIoLmo, RewriteKeepsEveryValue) {
  RDPN_SKIP_WITHOUT_LMO();
  const ScenePaths paths{lmo_scene()};
  const fs::path dir = test::fresh_temp_dir();
  const SceneGt gt = read_scene_gt(paths.scene_gt());
  const SceneGtInfo info = read_scene_gt_info(paths.scene_gt_info());
  write_scene_gt(dir / "scene_gt.json", gt);
  write_scene_gt_info(dir / "scene_gt_info.json", info);
  // Same values as the original, parsed independently of bop_io.
  EXPECT_EQ(read_json(dir / "scene_gt.json"), read_json(paths.scene_gt()));
  EXPECT_EQ(read_json(dir / "scene_gt_info.json"), read_json(paths.scene_gt_info()));
}

// --- bad input -----------------------------------------------------------------------------

TEST(BopIoErrors, MalformedJsonNamesTheFile) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt.json";
  write_text(file, "{\"3\": [{\"obj_id\": 1,}]}");
  const std::string message = test::error_of([&] { read_scene_gt(file); });
  EXPECT_TRUE(contains(message, file.string())) << message;
  EXPECT_TRUE(contains(message, "valid JSON")) << message;
}

TEST(BopIoErrors, MissingFileNamesTheFile) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt_info.json";
  const std::string message = test::error_of([&] { read_scene_gt_info(file); });
  EXPECT_TRUE(contains(message, file.string())) << message;
}

TEST(BopIoErrors, MissingFieldNamesImageInstanceAndField) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt.json";
  write_json(file, scene_gt_with_second_instance(
                       {{"cam_R_m2c", {1, 0, 0, 0, 1, 0, 0, 0, 1}}, {"cam_t_m2c", {0, 0, 1}}}));
  EXPECT_EQ(test::error_of([&] { read_scene_gt(file); }),
            file.string() + ": im_id 3, instance 1: obj_id: expected an integer, found missing");
}

TEST(BopIoErrors, WrongLengthRotation) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt.json";
  write_json(file, scene_gt_with_second_instance({{"cam_R_m2c", {1, 0, 0, 0, 1, 0, 0, 0}},
                                                  {"cam_t_m2c", {0, 0, 1}},
                                                  {"obj_id", 2}}));
  EXPECT_EQ(test::error_of([&] { read_scene_gt(file); }),
            file.string() +
                ": im_id 3, instance 1: cam_R_m2c: expected an array of 9 numbers, found 8 "
                "elements");
}

TEST(BopIoErrors, NonRotationMatrices) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt.json";
  // Scaled by 1.01: not orthonormal.
  write_json(file,
             scene_gt_with_second_instance({{"cam_R_m2c", {1.01, 0, 0, 0, 1.01, 0, 0, 0, 1.01}},
                                            {"cam_t_m2c", {0, 0, 1}},
                                            {"obj_id", 2}}));
  std::string message = test::error_of([&] { read_scene_gt(file); });
  EXPECT_TRUE(contains(message, file.string() + ": im_id 3, instance 1: cam_R_m2c: expected a "
                                                "rotation matrix"))
      << message;
  // A reflection: orthonormal, det = -1.
  write_json(file, scene_gt_with_second_instance({{"cam_R_m2c", {-1, 0, 0, 0, 1, 0, 0, 0, 1}},
                                                  {"cam_t_m2c", {0, 0, 1}},
                                                  {"obj_id", 2}}));
  message = test::error_of([&] { read_scene_gt(file); });
  EXPECT_TRUE(contains(message, "cam_R_m2c: expected a rotation matrix")) << message;
  EXPECT_TRUE(contains(message, "det = -1")) << message;
  // Within the tolerance (LM-O's own poses deviate by up to 2e-3): accepted exactly as read.
  write_json(file, scene_gt_with_second_instance({{"cam_R_m2c", {1.001, 0, 0, 0, 1, 0, 0, 0, 1}},
                                                  {"cam_t_m2c", {0, 0, 1}},
                                                  {"obj_id", 2}}));
  EXPECT_EQ(read_scene_gt(file).at(3).at(1).cam_from_obj.R(0, 0), 1.001);
}

TEST(BopIoErrors, WrongTypesAndKeys) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path file = dir / "scene_gt.json";
  write_json(file, scene_gt_with_second_instance({{"cam_R_m2c", {1, 0, 0, 0, 1, 0, 0, 0, 1}},
                                                  {"cam_t_m2c", {0, "z", 1}},
                                                  {"obj_id", 2}}));
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_gt(file); }),
                       ": im_id 3, instance 1: cam_t_m2c[1]: expected a number"));
  write_json(file, scene_gt_with_second_instance({{"cam_R_m2c", {1, 0, 0, 0, 1, 0, 0, 0, 1}},
                                                  {"cam_t_m2c", {0, 0, 1}},
                                                  {"obj_id", 2.5}}));
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_gt(file); }),
                       ": im_id 3, instance 1: obj_id: expected an integer, found 2.5"));
  write_text(file, "{\"three\": []}");
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_gt(file); }), "key \"three\""));
  write_text(file, "[1, 2]");
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_gt(file); }), file.string()));
  write_text(file, "{\"3\": {\"obj_id\": 1}}");
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_gt(file); }),
                       file.string() + ": im_id 3: expected an array of instances"));
}

TEST(BopIoErrors, SceneCameraFields) {
  const fs::path file = test::fresh_temp_dir() / "scene_camera.json";
  const json cam_K = {572.4114, 0.0, 325.2611, 0.0, 573.57043, 242.04899, 0.0, 0.0, 1.0};
  write_json(file,
             json{{"0", {{"cam_K", cam_K}, {"depth_scale", 0.1}}}, {"4", {{"cam_K", cam_K}}}});
  EXPECT_EQ(test::error_of([&] { read_scene_camera(file, 640, 480); }),
            file.string() + ": im_id 4: depth_scale: expected a number, found missing");
  write_json(file, json{{"4", {{"cam_K", {1, 2, 3}}, {"depth_scale", 0.1}}}});
  EXPECT_EQ(test::error_of([&] { read_scene_camera(file, 640, 480); }),
            file.string() + ": im_id 4: cam_K: expected an array of 9 numbers, found 3 elements");
  write_json(
      file,
      json{{"4",
            {{"cam_K", cam_K}, {"depth_scale", 0.1}, {"cam_R_w2c", {1, 0, 0, 0, 1, 0, 0, 0, 1}}}}});
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_camera(file, 640, 480); }),
                       file.string() + ": im_id 4: cam_t_w2c"));
  write_json(file, json{{"4",
                         {{"cam_K", cam_K},
                          {"depth_scale", 0.1},
                          {"cam_R_w2c", {2, 0, 0, 0, 1, 0, 0, 0, 1}},
                          {"cam_t_w2c", {0, 0, 0}}}}});
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_camera(file, 640, 480); }),
                       file.string() + ": im_id 4: cam_R_w2c: expected a rotation matrix"));
}

TEST(BopIoErrors, SceneGtInfoFields) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt_info.json";
  json good = {{"bbox_obj", {1, 2, 3, 4}}, {"bbox_visib", {1, 2, 3, 4}}, {"px_count_all", 10},
               {"px_count_valid", 9},      {"px_count_visib", 5},        {"visib_fract", 0.5}};
  json bad = good;
  bad["bbox_visib"] = {1, 2, 3};
  write_json(file, json{{"8", {good, bad}}});
  EXPECT_EQ(test::error_of([&] { read_scene_gt_info(file); }),
            file.string() +
                ": im_id 8, instance 1: bbox_visib: expected an array of 4 integers (x, y, w, h), "
                "found 3 elements");
  bad = good;
  bad.erase("px_count_valid");
  write_json(file, json{{"8", {bad}}});
  EXPECT_EQ(test::error_of([&] { read_scene_gt_info(file); }),
            file.string() +
                ": im_id 8, instance 0: px_count_valid: expected an integer, found "
                "missing");
  bad = good;
  bad["visib_fract"] = 1.5;
  write_json(file, json{{"8", {bad}}});
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_gt_info(file); }),
                       "instance 0: visib_fract: expected a number in [0, 1]"));
  bad = good;
  bad["bbox_obj"] = {1, 2, 3.5, 4};
  write_json(file, json{{"8", {bad}}});
  EXPECT_TRUE(contains(test::error_of([&] { read_scene_gt_info(file); }),
                       "instance 0: bbox_obj[2]: expected an integer"));
}

TEST(BopIoErrors, CameraJsonFields) {
  const fs::path file = test::fresh_temp_dir() / "camera.json";
  write_json(
      file,
      json{
          {"cx", 1.0}, {"cy", 1.0}, {"fx", 500.0}, {"fy", 500.0}, {"width", 640}, {"height", 480}});
  EXPECT_EQ(test::error_of([&] { read_camera_json(file); }),
            file.string() + ": depth_scale: expected a number, found missing");
  write_json(file, json{{"cx", 1.0},
                        {"cy", 1.0},
                        {"fx", 500.0},
                        {"fy", 500.0},
                        {"width", 640.5},
                        {"height", 480},
                        {"depth_scale", 1.0}});
  EXPECT_TRUE(contains(test::error_of([&] { read_camera_json(file); }),
                       file.string() + ": width: expected an integer"));
}

TEST(BopIoErrors, UnwritableFolderLeavesNothing) {
  const fs::path dir = test::fresh_temp_dir();
  write_text(dir / "regular_file", "not a folder");
  const fs::path file = dir / "regular_file" / "scene_gt.json";
  SceneGt gt;
  gt[0].push_back({1, Pose{}});
  const std::string message = test::error_of([&] { write_scene_gt(file, gt); });
  EXPECT_TRUE(contains(message, file.string())) << message;
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(temporary_path_for(file)));
  // Only the regular file is left in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(BopIoErrors, OverwriteReplacesTheWholeFile) {
  const fs::path file = test::fresh_temp_dir() / "scene_gt.json";
  SceneGt big;
  for (int im_id = 0; im_id < 20; ++im_id) big[im_id].push_back({1, Pose{}});
  write_scene_gt(file, big);
  SceneGt small;
  small[1].push_back({2, Pose{}});
  write_scene_gt(file, small);
  const SceneGt back = read_scene_gt(file);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back.at(1).at(0).obj_id, 2);
}

// --- paths ---------------------------------------------------------------------------------

TEST(BopIoPaths, ScenePathsAndPadding) {
  EXPECT_EQ(zero_padded6(0), "000000");
  EXPECT_EQ(zero_padded6(42), "000042");
  EXPECT_EQ(zero_padded6(123456), "123456");
  const ScenePaths paths{fs::path("/data/lmo/test/000002")};
  EXPECT_EQ(paths.scene_gt(), fs::path("/data/lmo/test/000002/scene_gt.json"));
  EXPECT_EQ(paths.scene_camera(), fs::path("/data/lmo/test/000002/scene_camera.json"));
  EXPECT_EQ(paths.scene_gt_info(), fs::path("/data/lmo/test/000002/scene_gt_info.json"));
  EXPECT_EQ(paths.rgb(3), fs::path("/data/lmo/test/000002/rgb/000003.png"));
  EXPECT_EQ(paths.rgb(3, ".jpg"), fs::path("/data/lmo/test/000002/rgb/000003.jpg"));
  EXPECT_EQ(paths.depth(3), fs::path("/data/lmo/test/000002/depth/000003.png"));
  EXPECT_EQ(paths.mask(3, 7), fs::path("/data/lmo/test/000002/mask/000003_000007.png"));
  EXPECT_EQ(paths.mask_visib(3, 7), fs::path("/data/lmo/test/000002/mask_visib/000003_000007.png"));
  EXPECT_EQ(paths.labels(12), fs::path("/data/lmo/test/000002/labels/000012.exr"));
}

TEST(BopIoPaths, ListSceneIds) {
  const fs::path split = test::fresh_temp_dir() / "train_pbr";
  for (const char* name : {"000010", "000002", "000000", "12345", "abcdef", "0000011"}) {
    fs::create_directories(split / name);
  }
  write_text(split / "000003", "a file, not a scene folder");
  EXPECT_EQ(list_scene_ids(split), (std::vector<int>{0, 2, 10}));
  const std::string message = test::error_of([&] { list_scene_ids(split / "absent"); });
  EXPECT_TRUE(contains(message, (split / "absent").string())) << message;
}

TEST(BopIoPaths, ListsLmoConformanceScene) {
  RDPN_SKIP_WITHOUT_LMO();
  EXPECT_EQ(list_scene_ids(test::lmo_dir() / "conformance" / "test"), (std::vector<int>{2}));
}

}  // namespace
}  // namespace rdpn
