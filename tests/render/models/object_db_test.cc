// Model info (diameter, bbox), models_info.json / anchors.json, and the object database.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "render/models/mesh_files.h"
#include "render/models/object_db.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/json_io.h"
#include "tests/render/error_of.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::expect_error;
using test::write_text;

double brute_force_diameter(const std::vector<Eigen::Vector3f>& points) {
  double best = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t j = i + 1; j < points.size(); ++j) {
      const double dx = double(points[j].x()) - double(points[i].x());
      const double dy = double(points[j].y()) - double(points[i].y());
      const double dz = double(points[j].z()) - double(points[i].z());
      best = std::max(best, dx * dx + dy * dy + dz * dz);
    }
  }
  return std::sqrt(best);
}

TriangleMesh point_mesh(std::vector<Eigen::Vector3f> points) {
  TriangleMesh mesh;
  mesh.vertices_mm = std::move(points);
  for (uint32_t i = 0; i + 2 < mesh.vertices_mm.size(); i += 3)
    mesh.faces.push_back({i, i + 1, i + 2});
  return mesh;
}

// A small textured, coloured tetrahedron.
TriangleMesh tetrahedron(float scale) {
  TriangleMesh mesh;
  mesh.vertices_mm = {{0, 0, 0}, {scale, 0, 0}, {0, scale, 0}, {0, 0, scale}};
  mesh.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (const auto& v : mesh.vertices_mm) {
    mesh.normals.push_back((v - Eigen::Vector3f::Constant(scale / 4)).normalized());
  }
  mesh.colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {51 / 255.0f, 102 / 255.0f, 153 / 255.0f}};
  mesh.uvs = {{0, 0}, {1, 0}, {0, 1}, {0.5f, 0.5f}};
  return mesh;
}

ObjectModel make_model(int id, TriangleMesh mesh, int k) {
  ObjectModel model;
  model.obj_id = id;
  model.mesh = std::move(mesh);
  model.info = compute_model_info(model.mesh);
  model.anchors = compute_anchors(model.mesh, k);
  EXPECT_EQ(
      model.anchors.anchors_mm(),
      farthest_point_anchors(model.mesh.vertices_mm, model.info.bbox_centre_mm().cast<float>(), k));
  return model;
}

void expect_bit_equal(const std::vector<Eigen::Vector3f>& a,
                      const std::vector<Eigen::Vector3f>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Eigen::Vector3f)), 0);
}

// ---------------------------------------------------------------------------------------------

TEST(ModelInfo, BoxDiameterAndBbox) {
  std::vector<Eigen::Vector3f> corners;
  for (int i = 0; i < 8; ++i) {
    corners.emplace_back(i & 1 ? 1.0f : -1.0f, i & 2 ? 2.5f : -1.5f, i & 4 ? 3.0f : -3.0f);
  }
  corners.emplace_back(0.0f, 0.0f, 0.0f);
  const ModelInfo info = compute_model_info(point_mesh(corners));
  EXPECT_DOUBLE_EQ(info.diameter_mm, std::sqrt(4.0 + 16.0 + 36.0));
  EXPECT_EQ(info.min_mm, Eigen::Vector3d(-1, -1.5, -3));
  EXPECT_EQ(info.size_mm, Eigen::Vector3d(2, 4, 6));
  EXPECT_EQ(info.bbox_centre_mm(), Eigen::Vector3d(0, 0.5, 0));
  EXPECT_TRUE(info.symmetries.empty());
}

TEST(ModelInfo, DiameterEqualsBruteForce) {
  std::mt19937 rng(11);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int shape = 0; shape < 3; ++shape) {
    std::vector<Eigen::Vector3f> points(3000);
    for (auto& p : points) {
      Eigen::Vector3f v(normal(rng), normal(rng), normal(rng));
      if (shape == 0) v = 40.0f * v.normalized();  // sphere: the pruning's worst case
      if (shape == 1) v = v.cwiseProduct(Eigen::Vector3f(80, 10, 5));  // elongated
      if (shape == 2) v = 30.0f * v + Eigen::Vector3f(500, -200, 90);  // off-centre blob
      p = v;
    }
    const ModelInfo info = compute_model_info(point_mesh(points));
    // Equal up to the rounding of one distance (fused multiply-adds may differ between the two).
    EXPECT_NEAR(info.diameter_mm, brute_force_diameter(points), 1e-12 * info.diameter_mm)
        << "shape " << shape;
  }
}

TEST(ModelInfo, MatchesLmoModelsInfo) {
  RDPN_SKIP_WITHOUT_LMO();
  const fs::path models = test::lmo_dir() / "models";
  const json shipped = read_json(models / "models_info.json");
  double worst_diameter = 0, worst_bbox = 0;
  for (const auto& item : shipped.items()) {
    const int id = std::stoi(item.key());
    const fs::path ply = models / model_file_name(id);
    const TriangleMesh mesh = import_mesh(ply);
    const auto start = std::chrono::steady_clock::now();
    const ModelInfo info = compute_model_info(mesh);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const ModelInfo expected = model_info_from_json(item.value(), item.key());
    const double d_diameter = std::abs(info.diameter_mm - expected.diameter_mm);
    const double d_bbox = std::max((info.min_mm - expected.min_mm).cwiseAbs().maxCoeff(),
                                   (info.size_mm - expected.size_mm).cwiseAbs().maxCoeff());
    std::printf(
        "[ lmo      ] obj %2d: %6zu vertices, diameter %.4f (file %.3f, |d| %.2g), "
        "bbox |d| %.2g, compute_model_info %.1f ms\n",
        id, mesh.vertices_mm.size(), info.diameter_mm, expected.diameter_mm, d_diameter, d_bbox,
        ms);
    EXPECT_LT(d_diameter, 0.01) << "obj " << id;
    EXPECT_LT(d_bbox, 1e-3) << "obj " << id;
    worst_diameter = std::max(worst_diameter, d_diameter);
    worst_bbox = std::max(worst_bbox, d_bbox);
  }
  std::printf("[ lmo      ] worst |diameter - file| %.3g mm, worst |min/size - file| %.3g mm\n",
              worst_diameter, worst_bbox);
}

TEST(ModelInfo, JsonRoundTripWithSymmetries) {
  ModelInfo info;
  info.diameter_mm = 123.456789012;
  info.min_mm = {-1.5, 2.25, -0.1};
  info.size_mm = {3, 4.5, 0.2};
  const json symmetries = {
      {"symmetries_discrete",
       json::array({json::array({-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 2.5, 0, 0, 0, 1})})},
      {"symmetries_continuous", json::array({json{{"axis", {0, 0, 1}}, {"offset", {0, 0, 0}}}})}};
  read_symmetries_json(symmetries, "test", info.symmetries);
  const json entry = model_info_to_json(info);
  // Written back as read: integers stay integers (the same bytes for a BOP file).
  EXPECT_EQ(entry["symmetries_discrete"].dump(), symmetries["symmetries_discrete"].dump());
  EXPECT_EQ(entry["symmetries_continuous"].dump(), symmetries["symmetries_continuous"].dump());
  for (const char* key : {"diameter", "min_x", "min_y", "min_z", "size_x", "size_y", "size_z"}) {
    EXPECT_TRUE(entry.contains(key)) << key;
  }
  const ModelInfo back = model_info_from_json(json::parse(entry.dump()), "test");
  EXPECT_EQ(back.diameter_mm, info.diameter_mm);
  EXPECT_EQ(back.min_mm, info.min_mm);
  EXPECT_EQ(back.size_mm, info.size_mm);
  ASSERT_EQ(back.symmetries.discrete.size(), 1u);
  EXPECT_EQ(back.symmetries.discrete[0].transform.R, info.symmetries.discrete[0].transform.R);
  EXPECT_EQ(back.symmetries.discrete[0].transform.t_mm, Eigen::Vector3d(0, 0, 2.5));
  ASSERT_EQ(back.symmetries.continuous.size(), 1u);
  EXPECT_EQ(back.symmetries.continuous[0].axis, Eigen::Vector3d::UnitZ());
  // Without symmetries the keys are left out, as BOP writes them.
  ModelInfo plain = info;
  plain.symmetries = ModelSymmetries();
  EXPECT_FALSE(model_info_to_json(plain).contains("symmetries_discrete"));
  EXPECT_FALSE(model_info_to_json(plain).contains("symmetries_continuous"));
}

TEST(ModelInfo, RejectsMalformedEntries) {
  const json good = json::parse(
      R"({"diameter": 10, "min_x": 0, "min_y": 0, "min_z": 0, "size_x": 1, "size_y": 1, "size_z": 1})");
  EXPECT_NO_THROW(model_info_from_json(good, "info.json: \"1\""));
  json missing = good;
  missing.erase("size_y");
  expect_error([&] { model_info_from_json(missing, "info.json: \"1\""); },
               {"info.json: \"1\"", "size_y", "expected a number", "missing"});
  json text = good;
  text["diameter"] = "big";
  expect_error([&] { model_info_from_json(text, "info.json: \"1\""); },
               {"info.json", "diameter", "expected a finite number", "big"});
  json short_matrix = good;
  short_matrix["symmetries_discrete"] = json::array({json::array({1, 0, 0, 0, 1, 0, 0, 0, 1})});
  expect_error([&] { model_info_from_json(short_matrix, "info.json: \"1\""); },
               {"info.json: \"1\": symmetries_discrete[0]", "expected 16 numbers",
                "an array of 9 elements"});
  json not_list = good;
  not_list["symmetries_discrete"] = 5;
  expect_error([&] { model_info_from_json(not_list, "info.json: \"1\""); },
               {"symmetries_discrete", "expected a list of 4x4 transforms"});
  json no_axis = good;
  no_axis["symmetries_continuous"] = json::array({json{{"offset", {0, 0, 0}}}});
  expect_error([&] { model_info_from_json(no_axis, "info.json: \"1\""); },
               {"symmetries_continuous[0]", "axis", "expected 3 numbers", "missing"});
  json long_offset = good;
  long_offset["symmetries_continuous"] =
      json::array({json{{"axis", {0, 0, 1}}, {"offset", {0, 0, 0, 0}}}});
  expect_error([&] { model_info_from_json(long_offset, "info.json: \"1\""); },
               {"symmetries_continuous[0]: offset", "expected 3 numbers", "4 elements"});
}

// ---------------------------------------------------------------------------------------------

TEST(ObjectDb, LoadsLmoFolderWithSymmetries) {
  RDPN_SKIP_WITHOUT_LMO();
  const fs::path models = test::lmo_dir() / "models";
  const auto start = std::chrono::steady_clock::now();
  const ObjectDb db = ObjectDb::load(models);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ timing   ] ObjectDb::load(%s): %.0f ms\n", models.c_str(), ms);
  EXPECT_EQ(db.ids(), (std::vector<int>{1, 5, 6, 8, 9, 10, 11, 12}));
  const json shipped = read_json(models / "models_info.json");
  for (int id : db.ids()) {
    const ObjectModel& model = db.at(id);
    EXPECT_EQ(model.obj_id, id);
    EXPECT_EQ(model.anchors.size(), 32);
    EXPECT_GT(model.mesh.vertices_mm.size(), 1000u);
    EXPECT_TRUE(model.mesh.has_colors());
    EXPECT_TRUE(model.mesh.has_normals());
    EXPECT_DOUBLE_EQ(model.info.diameter_mm, shipped[std::to_string(id)]["diameter"].get<double>());
    const bool symmetric = id == 10 || id == 11;
    EXPECT_EQ(model.info.symmetries.discrete.empty(), !symmetric) << "obj " << id;
  }
  for (const char* id : {"10", "11"}) {
    json written = json::object();
    write_symmetries_json(db.at(std::stoi(id)).info.symmetries, written);
    EXPECT_EQ(written["symmetries_discrete"], shipped[id]["symmetries_discrete"]) << id;
  }
  // The file's vertex list as it is: obj_000001.ply declares 5841 vertices.
  EXPECT_EQ(db.at(1).mesh.vertices_mm.size(), 5841u);
  EXPECT_EQ(db.at(1).mesh.faces.size(), 11678u);
  // Anchors are deterministic and start at the vertex farthest from the bbox centre.
  const ObjectDb again = ObjectDb::load(models);
  EXPECT_EQ(again.at(5).anchors.anchors_mm(), db.at(5).anchors.anchors_mm());
}

TEST(ObjectDb, SaveLoadRoundTrip) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path source = dir / "source";
  fs::create_directories(source);
  ASSERT_TRUE(cv::imwrite((source / "paint.png").string(),
                          cv::Mat(4, 4, CV_8UC3, cv::Scalar(40, 80, 120))));
  ObjectDb db;
  TriangleMesh textured = tetrahedron(10.1f);
  textured.texture = fs::absolute(source / "paint.png");
  db.add(make_model(3, textured, 4));
  std::vector<Eigen::Vector3f> cloud;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uniform(-20.0f, 20.0f);
  for (int i = 0; i < 300; ++i) cloud.emplace_back(uniform(rng), uniform(rng), uniform(rng));
  ObjectModel blob = make_model(12, point_mesh(cloud), 32);
  blob.info.symmetries.continuous = {{Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero()}};
  db.add(blob);

  const fs::path out = dir / "models";
  db.save(out);
  for (const char* name :
       {"obj_000003.ply", "obj_000012.ply", "obj_000003.png", "models_info.json", "anchors.json"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  const ObjectDb back = ObjectDb::load(out);
  ASSERT_EQ(back.ids(), (std::vector<int>{3, 12}));
  for (int id : {3, 12}) {
    const ObjectModel& a = db.at(id);
    const ObjectModel& b = back.at(id);
    expect_bit_equal(a.mesh.vertices_mm, b.mesh.vertices_mm);
    EXPECT_EQ(a.mesh.faces, b.mesh.faces);
    expect_bit_equal(a.anchors.anchors_mm(), b.anchors.anchors_mm());
    EXPECT_EQ(a.info.diameter_mm, b.info.diameter_mm);
    EXPECT_EQ(a.info.min_mm, b.info.min_mm);
    EXPECT_EQ(a.info.size_mm, b.info.size_mm);
    ASSERT_EQ(a.info.symmetries.continuous.size(), b.info.symmetries.continuous.size());
    for (size_t i = 0; i < a.info.symmetries.continuous.size(); ++i) {
      EXPECT_EQ(a.info.symmetries.continuous[i].axis, b.info.symmetries.continuous[i].axis);
      EXPECT_EQ(a.info.symmetries.continuous[i].offset_mm,
                b.info.symmetries.continuous[i].offset_mm);
    }
  }
  const TriangleMesh& mesh = back.at(3).mesh;
  EXPECT_EQ(mesh.colors, textured.colors);
  EXPECT_EQ(mesh.uvs, textured.uvs);
  expect_bit_equal(mesh.normals, textured.normals);
  EXPECT_EQ(mesh.texture, fs::absolute(out / "obj_000003.png").lexically_normal());
  // Saving again over the folder gives the same bytes (stable, deterministic output).
  const std::string info_before = read_file(out / "models_info.json");
  back.save(out);
  EXPECT_EQ(read_file(out / "models_info.json"), info_before);
}

TEST(ObjectDb, AnchorsJsonKeepsFloatsExactly) {
  const fs::path file = test::fresh_temp_dir() / "anchors.json";
  const std::map<int, std::vector<Eigen::Vector3f>> anchors = {
      {2, {{0.1f, -1e-8f, 123.456f}, {3.4028235e38f, 1.17549435e-38f, -0.0f}}}, {10, {{1, 2, 3}}}};
  write_anchors_json(file, anchors);
  const auto back = read_anchors_json(file);
  ASSERT_EQ(back.size(), 2u);
  expect_bit_equal(back.at(2), anchors.at(2));
  expect_bit_equal(back.at(10), anchors.at(10));
  EXPECT_NE(read_file(file).find("0.1,"), std::string::npos) << "shortest float form expected";

  write_text(file, R"({"4": [[1, 2], [3, 4, 5]]})");
  expect_error([&] { read_anchors_json(file); },
               {file.string(), "\"4\"[0]", "expected 3 numbers", "an array of 2 elements"});
  write_text(file, R"({"four": [[1, 2, 3]]})");
  expect_error([&] { read_anchors_json(file); }, {file.string(), "four"});
}

TEST(ObjectDb, MalformedModelsInfoNamesTheFile) {
  const fs::path dir = test::fresh_temp_dir();
  write_ply(dir / "obj_000001.ply", tetrahedron(5));
  write_text(dir / "models_info.json", "{\"1\": {\"diameter\": 1,");
  expect_error([&] { ObjectDb::load(dir); },
               {(dir / "models_info.json").string(), "expected valid JSON"});
  write_text(dir / "models_info.json",
             R"({"1": {"diameter": 8.66, "min_x": 0, "min_y": 0, "min_z": 0,
                       "size_x": 5, "size_y": 5, "size_z": 5,
                       "symmetries_discrete": [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]]}})");
  expect_error([&] { ObjectDb::load(dir); }, {(dir / "models_info.json").string(), "\"1\"",
                                              "symmetries_discrete[0]", "expected 16 numbers"});
  write_text(dir / "models_info.json",
             R"({"1": {"diameter": 8.66, "min_x": 0, "min_y": 0, "min_z": 0,
                       "size_x": 5, "size_y": 5, "size_z": 5},
                 "2": {"diameter": 8.66, "min_x": 0, "min_y": 0, "min_z": 0,
                       "size_x": 5, "size_y": 5, "size_z": 5}})");
  expect_error([&] { ObjectDb::load(dir); },
               {(dir / "obj_000002.ply").string(), "expected the model file", "no such file"});
  write_text(dir / "models_info.json", R"({"x1": {}})");
  expect_error([&] { ObjectDb::load(dir); }, {(dir / "models_info.json").string(), "x1"});
  expect_error([&] { ObjectDb::load(dir / "absent"); }, {"absent", "no such folder"});
}

TEST(ObjectDb, AtUnknownIdThrows) {
  ObjectDb db;
  db.add(make_model(7, tetrahedron(2), 2));
  EXPECT_TRUE(db.contains(7));
  EXPECT_EQ(db.at(7).obj_id, 7);
  expect_error([&] { db.at(8); }, {"obj_id", "expected one of 7", "found 8"});
}

TEST(ObjectDb, FailedSaveLeavesNoCompleteFolder) {
  const fs::path dir = test::fresh_temp_dir();
  ObjectDb db;
  db.add(make_model(1, tetrahedron(3), 4));
  db.add(make_model(2, tetrahedron(4), 4));
  // Something that cannot be replaced stands where obj_000002.ply must go.
  fs::create_directories(dir / "obj_000002.ply" / "occupied");
  EXPECT_THROW(db.save(dir), Error);
  EXPECT_FALSE(fs::exists(dir / "models_info.json")) << "an incomplete folder looks complete";
  EXPECT_FALSE(fs::exists(dir / "anchors.json"));
  EXPECT_TRUE(fs::is_directory(dir / "obj_000002.ply"));
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_NE(entry.path().filename().string().rfind(".tmp-", 0), 0u)
        << "temporary file left: " << entry.path();
  }
  // An object without anchors is refused before anything is written.
  const fs::path other = dir / "other";
  ObjectDb no_anchors;
  ObjectModel model = make_model(5, tetrahedron(3), 4);
  model.anchors = AnchorSet();
  no_anchors.add(model);
  expect_error([&] { no_anchors.save(other); }, {"obj_000005.ply", "anchors"});
  EXPECT_FALSE(fs::exists(other / "obj_000005.ply"));
}

TEST(ObjectDb, LoadUsesStoredAnchorsAndChecksThem) {
  const fs::path dir = test::fresh_temp_dir();
  ObjectDb db;
  db.add(make_model(1, tetrahedron(3), 3));
  db.save(dir);
  EXPECT_EQ(ObjectDb::load(dir, 1).at(1).anchors.size(), 3);  // stored anchors win over K
  write_text(dir / "anchors.json", R"({"2": [[0, 0, 0]]})");
  expect_error([&] { ObjectDb::load(dir); },
               {(dir / "anchors.json").string(), "\"1\"", "expected anchors for every object"});
  fs::remove(dir / "anchors.json");
  EXPECT_EQ(ObjectDb::load(dir, 4).at(1).anchors.size(), 4);  // computed without the file
  expect_error([&] { ObjectDb::load(dir, 5); },
               {"obj_000001.ply", "at most the number of vertices (4)"});
}

}  // namespace
}  // namespace rdpn
