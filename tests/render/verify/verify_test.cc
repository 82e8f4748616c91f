// rdpn-render verify: a clean synthetic split passes every check, and each deliberate break of
// one file is caught by the check meant for it.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <opencv2/core.hpp>
#include <string>

#include "render/dataset/dataset_writer.h"
#include "render/geometry/anchors.h"
#include "render/io/bop_io.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "render/util/error.h"
#include "render/verify/verify.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

constexpr int kAnchors = 8;
const char* const kSplit = "train";

/// An axis-aligned box centred at the origin, each face an n x n grid of quads (its own
/// vertices), counter-clockwise seen from outside.
TriangleMesh grid_box(const Eigen::Vector3f& size_mm, int n) {
  TriangleMesh mesh;
  const Eigen::Vector3f half = 0.5f * size_mm;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;  // (a, b, axis) is right-handed
      const uint32_t base = static_cast<uint32_t>(mesh.vertices_mm.size());
      for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
          Eigen::Vector3f p;
          p[axis] = sign * half[axis];
          p[a] = -half[a] + size_mm[a] * i / n;
          p[b] = -half[b] + size_mm[b] * j / n;
          mesh.vertices_mm.push_back(p);
        }
      }
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const uint32_t v00 = base + j * (n + 1) + i, v10 = v00 + 1, v01 = v00 + (n + 1),
                         v11 = v01 + 1;
          if (sign > 0) {
            mesh.faces.push_back({v00, v10, v11});
            mesh.faces.push_back({v00, v11, v01});
          } else {
            mesh.faces.push_back({v00, v11, v10});
            mesh.faces.push_back({v00, v01, v11});
          }
        }
      }
    }
  }
  return mesh;
}

ObjectModel make_model(int obj_id, const Eigen::Vector3f& size_mm, int grid) {
  ObjectModel model;
  model.obj_id = obj_id;
  model.mesh = grid_box(size_mm, grid);
  model.info = compute_model_info(model.mesh);
  model.anchors =
      AnchorSet(farthest_point_anchors(model.mesh.vertices_mm, Eigen::Vector3f::Zero(), kAnchors));
  return model;
}

Pose pose(double ax, double ay, double az, const Eigen::Vector3d& t_mm) {
  Pose p;
  p.R = (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  p.t_mm = t_mm;
  return p;
}

ImageCamera test_camera() {
  ImageCamera camera;
  camera.intrinsics.fx = 260;
  camera.intrinsics.fy = 230;  // fx != fy, so swapping them shows
  camera.intrinsics.cx = 79.3;
  camera.intrinsics.cy = 61.6;
  camera.intrinsics.width = 160;
  camera.intrinsics.height = 120;
  camera.depth_scale = 0.1;
  return camera;
}

/// DATASET with models/ (a cube and a box, K = 8), camera.json and one scene of three images
/// of both objects, overlapping, written by SceneWriter.
fs::path make_dataset(const fs::path& root) {
  const fs::path dataset = root / "dataset";
  {
    ObjectDb db;
    db.add(make_model(1, {50, 50, 50}, 1));  // anchors: its 8 corners
    db.add(make_model(2, {80, 40, 30}, 3));
    db.save(dataset / "models");
  }
  const ObjectDb db = ObjectDb::load(dataset / "models");
  const LabelRenderer renderer(db);
  const ImageCamera camera = test_camera();
  write_camera_json(dataset / "camera.json", camera);
  SceneWriter writer(dataset / kSplit, 0);
  for (int im_id = 0; im_id < 3; ++im_id) {
    FrameRecord frame;
    frame.im_id = im_id;
    frame.camera = camera;
    frame.gt = {{1, pose(0.3 + 0.2 * im_id, -0.5, 0.7, {-25.0 + 5 * im_id, -8, 420})},
                {2, pose(-0.4, 0.6 + 0.1 * im_id, 0.2, {30, 10.0 - 4 * im_id, 470})}};
    frame.rendered = renderer.render(camera.intrinsics, frame.gt);
    set_bop_visibility(renderer, {}, PixelConvention::kOpenCv, frame);
    frame.rgb =
        cv::Mat(camera.intrinsics.height, camera.intrinsics.width, CV_8UC3, cv::Scalar(40, 60, 80));
    writer.add_frame(frame);
  }
  writer.finish();
  return dataset;
}

/// The clean dataset, made once per test binary run, copied for every test that breaks it.
const fs::path& clean_dataset() {
  static const fs::path dataset = [] {
    const fs::path root =
        fs::temp_directory_path() / ("rdpn-test-verify-clean-" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    return make_dataset(root);
  }();
  return dataset;
}

fs::path copy_of_clean(const fs::path& dir) {
  const fs::path copy = dir / "dataset";
  fs::copy(clean_dataset(), copy, fs::copy_options::recursive);
  return copy;
}

VerifyOptions options_for(const fs::path& dataset) {
  VerifyOptions options;
  options.dataset_dir = dataset;
  options.split = kSplit;
  return options;
}

const CheckRow& row(const VerifyResult& result, const std::string& prefix) {
  for (const CheckRow& r : result.rows) {
    if (r.name.rfind(prefix + " ", 0) == 0) return r;
  }
  throw std::runtime_error("no row " + prefix);
}

ScenePaths scene0(const fs::path& dataset) {
  return {dataset / kSplit / "000000"};
}

/// Applies `edit` to a copy of the clean dataset and verifies it.
VerifyResult verify_broken(const std::function<void(const fs::path&)>& edit) {
  const fs::path dataset = copy_of_clean(test::fresh_temp_dir());
  edit(dataset);
  return verify_dataset(options_for(dataset));
}

void edit_scene_gt(const fs::path& dataset, const std::function<void(GtInstance&)>& edit) {
  const ScenePaths paths = scene0(dataset);
  SceneGt gt = read_scene_gt(paths.scene_gt());
  for (auto& [im_id, instances] : gt) {
    for (GtInstance& instance : instances) edit(instance);
  }
  write_scene_gt(paths.scene_gt(), gt);
}

void edit_scene_camera(const fs::path& dataset, const std::function<void(ImageCamera&)>& edit) {
  const ScenePaths paths = scene0(dataset);
  const ImageCamera base = test_camera();
  SceneCamera cameras =
      read_scene_camera(paths.scene_camera(), base.intrinsics.width, base.intrinsics.height);
  for (auto& [im_id, camera] : cameras) edit(camera);
  write_scene_camera(paths.scene_camera(), cameras);
}

/// Rewrites every label file; edit(labels, gt, pixel index) for every labelled pixel.
void edit_labels(const fs::path& dataset,
                 const std::function<void(LabelImage&, const GtInstance&, size_t)>& edit) {
  const ScenePaths paths = scene0(dataset);
  const SceneGt gt = read_scene_gt(paths.scene_gt());
  const ObjectDb db = ObjectDb::load(dataset / "models");
  for (const auto& [im_id, instances] : gt) {
    LabelImage labels = read_label_exr(paths.labels(im_id), instance_anchors(db, instances));
    for (size_t i = 0; i < labels.pixel_count(); ++i) {
      if (labels.instance[i] != 0) edit(labels, instances.at(labels.instance[i] - 1), i);
    }
    // Version 1: the edit may break residuals, which a version-2 file cannot hold.
    write_label_exr(paths.labels(im_id), labels, {}, LabelFormat::kPlain);
  }
}

void expect_caught(const VerifyResult& result, const std::string& prefix) {
  EXPECT_FALSE(result.passed());
  const CheckRow& r = row(result, prefix);
  EXPECT_GT(r.failures, 0) << prefix << "\n" << format_verify_table(result);
  EXPECT_FALSE(r.examples.empty());
}

TEST(VerifyTest, CleanDatasetPassesEveryCheck) {
  const VerifyResult result = verify_dataset(options_for(clean_dataset()));
  EXPECT_TRUE(result.passed()) << format_verify_table(result);
  EXPECT_EQ(result.failures(), 0);
  EXPECT_EQ(result.scenes, 1);
  ASSERT_EQ(result.images.size(), 3u);
  EXPECT_EQ(result.instances, 6);
  EXPECT_GT(result.labelled_pixels, 1000);
  EXPECT_EQ(result.anchors_k, kAnchors);
  EXPECT_TRUE(result.anchors_from_file);
  for (const CheckRow& r : result.rows) {
    EXPECT_GT(r.checked, 0) << r.name;
    EXPECT_EQ(r.failures, 0) << r.name;
  }
  EXPECT_EQ(row(result, "1").checked, 6);  // every instance is visible
  EXPECT_EQ(row(result, "8a").checked, 3);
  EXPECT_LT(row(result, "3a").worst, 0.01);
  EXPECT_EQ(row(result, "6b").worst, 0.0);  // the same label pass: bit-exact
}

TEST(VerifyTest, ResultDoesNotDependOnThreadCount) {
  VerifyResult one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = verify_broken([](const fs::path& d) {
      edit_labels(d, [](LabelImage& l, const GtInstance&, size_t i) { l.region[i] += 1; });
    });
  }
  two = verify_broken([](const fs::path& d) {
    edit_labels(d, [](LabelImage& l, const GtInstance&, size_t i) { l.region[i] += 1; });
  });
  ASSERT_EQ(one.rows.size(), two.rows.size());
  for (size_t r = 0; r < one.rows.size(); ++r) {
    EXPECT_EQ(one.rows[r].checked, two.rows[r].checked);
    EXPECT_EQ(one.rows[r].failures, two.rows[r].failures);
    EXPECT_EQ(one.rows[r].worst, two.rows[r].worst);
    EXPECT_EQ(one.rows[r].examples, two.rows[r].examples);
  }
}

TEST(VerifyTest, DepthScaleOffByTenIsCaught) {
  const VerifyResult result = verify_broken(
      [](const fs::path& d) { edit_scene_camera(d, [](ImageCamera& c) { c.depth_scale *= 10; }); });
  expect_caught(result, "8b");
  expect_caught(result, "3b");
  EXPECT_GT(row(result, "8b").worst, 5.0);  // ratio 10
}

TEST(VerifyTest, TransposedRotationIsCaught) {
  const VerifyResult result = verify_broken([](const fs::path& d) {
    edit_scene_gt(d, [](GtInstance& g) { g.cam_from_obj.R.transposeInPlace(); });
  });
  expect_caught(result, "3a");
  expect_caught(result, "6a");
}

TEST(VerifyTest, TranslationInMetresIsCaught) {
  const VerifyResult result = verify_broken([](const fs::path& d) {
    edit_scene_gt(d, [](GtInstance& g) { g.cam_from_obj.t_mm /= 1000; });
  });
  expect_caught(result, "3a");
  expect_caught(result, "3b");
  expect_caught(result, "5");
}

TEST(VerifyTest, SwappedFocalLengthsAreCaught) {
  const VerifyResult result = verify_broken([](const fs::path& d) {
    edit_scene_camera(d, [](ImageCamera& c) { std::swap(c.intrinsics.fx, c.intrinsics.fy); });
  });
  expect_caught(result, "3a");
  expect_caught(result, "6a");
}

TEST(VerifyTest, MaskVisibShiftedByOnePixelIsCaught) {
  const VerifyResult result = verify_broken([](const fs::path& d) {
    const fs::path file = scene0(d).mask_visib(1, 0);
    const cv::Mat mask = read_image(file);
    cv::Mat shifted = cv::Mat::zeros(mask.size(), mask.type());
    mask(cv::Rect(0, 0, mask.cols - 1, mask.rows))
        .copyTo(shifted(cv::Rect(1, 0, mask.cols - 1, mask.rows)));
    write_image(file, shifted);
  });
  expect_caught(result, "4a");
  EXPECT_EQ(row(result, "4a").failures, 1);
  EXPECT_NE(row(result, "4a").examples.at(0).find("scene 0 im 1 gt 0"), std::string::npos);
  EXPECT_EQ(row(result, "1").failures, 0);  // the label file itself is fine
}

TEST(VerifyTest, AnchorsOfAnotherObjectAreCaught) {
  const VerifyResult result = verify_broken([](const fs::path& d) {
    auto anchors = read_anchors_json(d / "models" / "anchors.json");
    anchors[1] = anchors.at(2);
    write_anchors_json(d / "models" / "anchors.json", anchors);
  });
  // The split's label files are version 2: their residuals are derived from these anchors, so
  // decoding (1) holds and the regions stop being the nearest anchors (2).
  expect_caught(result, "2");
  expect_caught(result, "7a");
  EXPECT_EQ(row(result, "7a").failures, 1);
}

TEST(VerifyTest, ResidualsInTheCameraFrameAreCaught) {
  const VerifyResult result = verify_broken([](const fs::path& d) {
    edit_labels(d, [](LabelImage& l, const GtInstance& g, size_t i) {
      const Eigen::Vector3d r =
          g.cam_from_obj.R * Eigen::Vector3d(l.res_x[i], l.res_y[i], l.res_z[i]);
      l.res_x[i] = static_cast<float>(r.x());
      l.res_y[i] = static_cast<float>(r.y());
      l.res_z[i] = static_cast<float>(r.z());
    });
  });
  expect_caught(result, "1");
  EXPECT_EQ(row(result, "1").failures, 6);
  EXPECT_EQ(row(result, "2").failures, 0);  // regions are untouched
}

TEST(VerifyTest, RegionLabelsOffByOneAreCaught) {
  const VerifyResult result = verify_broken([](const fs::path& d) {
    edit_labels(d, [](LabelImage& l, const GtInstance&, size_t i) { l.region[i] += 1; });
  });
  expect_caught(result, "2");
  EXPECT_EQ(row(result, "2").failures, 6);
}

TEST(VerifyTest, RegionOfAnExactTieIsAccepted) {
  // On the cube (obj 1) the anchors are its corners: a point with x = 0 is exactly as far from
  // (25, y, z) as from (-25, y, z). Label one pixel with the higher-index anchor of such a tie
  // (AnchorSet::nearest picks the lower), and another with a wrong, non-tied region.
  const VerifyResult result = verify_broken([](const fs::path& d) {
    const ObjectDb db = ObjectDb::load(d / "models");
    const AnchorSet& anchors = db.at(1).anchors;
    const ScenePaths paths = scene0(d);
    const SceneGt gt = read_scene_gt(paths.scene_gt());
    LabelImage labels = read_label_exr(paths.labels(0), instance_anchors(db, gt.at(0)));
    int edited = 0;
    for (size_t i = 0; i < labels.pixel_count() && edited < 2; ++i) {
      if (labels.instance[i] != 1) continue;
      const Eigen::Vector3f obj(0.f, labels.obj_y[i], labels.obj_z[i]);
      std::vector<int> tied;
      float best = std::numeric_limits<float>::infinity();
      for (int a = 0; a < anchors.size(); ++a) {
        const Eigen::Vector3f diff = obj - anchors[a];
        const float d2 = (diff.x() * diff.x() + diff.y() * diff.y()) + diff.z() * diff.z();
        if (d2 < best) tied.clear(), best = d2;
        if (d2 == best) tied.push_back(a);
      }
      if (tied.size() < 2) continue;
      ASSERT_EQ(anchors.nearest(obj), tied.front());
      // edited 0: the other anchor of the tie (fine); edited 1: the farthest anchor (wrong).
      int region = tied.back();
      if (edited == 1) {
        float farthest = -1;
        for (int a = 0; a < anchors.size(); ++a) {
          if ((obj - anchors[a]).squaredNorm() > farthest) {
            farthest = (obj - anchors[a]).squaredNorm();
            region = a;
          }
        }
      }
      const Eigen::Vector3f residual = obj - anchors[region];
      labels.obj_x[i] = obj.x();
      labels.region[i] = static_cast<uint32_t>(region) + 1;
      labels.res_x[i] = residual.x();
      labels.res_y[i] = residual.y();
      labels.res_z[i] = residual.z();
      ++edited;
      i += 200;  // the second edit in another part of the object
    }
    ASSERT_EQ(edited, 2);
    write_label_exr(paths.labels(0), labels);
  });
  const CheckRow& region = row(result, "2");
  EXPECT_EQ(region.failures, 1) << format_verify_table(result);
  ASSERT_EQ(region.examples.size(), 1u);
  EXPECT_NE(region.examples[0].find("1 of "), std::string::npos) << region.examples[0];
  EXPECT_EQ(row(result, "1").failures, 0);   // both decode
  EXPECT_EQ(row(result, "3a").failures, 1);  // the moved points are off the depth ray
}

TEST(VerifyTest, MissingFilesAreUnusableInput) {
  EXPECT_THROW(verify_dataset(options_for(test::fresh_temp_dir() / "nothing")), Error);
  const fs::path dataset = copy_of_clean(test::fresh_temp_dir());
  fs::remove(scene0(dataset).labels(2));
  EXPECT_THROW(
      {
        try {
          verify_dataset(options_for(dataset));
        } catch (const Error& error) {
          EXPECT_NE(std::string(error.what()).find("000002.exr"), std::string::npos)
              << error.what();
          throw;
        }
      },
      Error);
}

TEST(VerifyTest, ReportWritesPicturesAndIndex) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path dataset = copy_of_clean(dir);
  edit_scene_gt(dataset, [](GtInstance& g) { g.cam_from_obj.t_mm.x() += 3; });
  const DatasetVerifier verifier(options_for(dataset));
  const VerifyResult result = verifier.run();
  EXPECT_FALSE(result.passed());
  ReportOptions report;
  report.dir = dir / "report";
  report.max_images = 2;
  const fs::path index = write_verify_report(verifier, result, report);
  ASSERT_TRUE(fs::exists(index));
  std::ifstream in(index);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| check |"), std::string::npos);
  EXPECT_NE(text.find("FAIL"), std::string::npos);
  for (const char* kind : {"regions", "residual", "obj_coords", "geometry_error", "depth_png_error",
                           "vs_rendered", "masks"}) {
    const std::string name = std::string("scene000000_im000000_") + kind + ".png";
    EXPECT_TRUE(fs::exists(report.dir / name)) << name;
    EXPECT_NE(text.find(name), std::string::npos) << name;
    const cv::Mat image = read_image(report.dir / name);
    EXPECT_EQ(image.cols, 160);
    EXPECT_EQ(image.type(), CV_8UC3);
  }
  EXPECT_FALSE(fs::exists(report.dir / "scene000000_im000002_regions.png"));  // 2 images only
}

int run_cli(const std::string& arguments) {
  const std::string command =
      test::render_binary().string() + " verify " + arguments + " > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(VerifyCliTest, ExitCodesPassFailUnusable) {
  const fs::path dir = test::fresh_temp_dir();
  const fs::path clean = clean_dataset();
  EXPECT_EQ(run_cli("--dataset " + clean.string() + " --split train"), 0);
  EXPECT_EQ(run_cli("--dataset " + clean.string() + " --split train --scenes 0:0 --report " +
                    (dir / "report").string()),
            0);
  EXPECT_TRUE(fs::exists(dir / "report" / "index.md"));
  const fs::path broken = copy_of_clean(dir);
  edit_scene_camera(broken, [](ImageCamera& c) { c.depth_scale *= 10; });
  EXPECT_EQ(run_cli("--dataset " + broken.string() + " --split train"), 1);
  EXPECT_EQ(run_cli("--dataset " + (dir / "missing").string() + " --split train"), 2);
  EXPECT_EQ(run_cli("--dataset " + clean.string() + " --split nosuchsplit"), 2);
  EXPECT_EQ(run_cli("--dataset " + clean.string() + " --split train --scenes 5:9"), 2);
}

}  // namespace
}  // namespace rdpn
