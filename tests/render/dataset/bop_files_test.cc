// The BOP files of rendered scenes follow BOP's definitions: mask_visib/ and scene_gt_info.json by
// the bop19 rule against the clean depth (the exact partition stays in the label file), the box
// rule of calc_gt_info.py for fully hidden instances, the toolkit's half-pixel convention on
// request; `labels` and `verify` agree with `scenes` on the same files.
//
// The scene is analytic: camera f = 50 px, principal point (31.3, 23.3), 64 x 48 px; a front quad
// x in [-150, 0] mm at z = 500, a back quad +-240 mm at z = 510 (10 mm behind: within bop19's
// 15 mm), a 40 mm box at z = 600 behind both (fully hidden), and a distractor quad (not ground
// truth) x, y in [60, 240] at z = 450 (60 mm in front of the back quad).
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/dataset/dataset_labels.h"
#include "render/dataset/dataset_writer.h"
#include "render/geometry/pixel_convention.h"
#include "render/io/bop_io.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "render/util/atomic_file.h"
#include "render/verify/verify.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"
#include "tests/render/test_scenes.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

constexpr char kSplit[] = "train_pbr";

using test::instance_at;

ImageCamera analytic_camera() {
  ImageCamera camera;
  camera.intrinsics.fx = camera.intrinsics.fy = 50;
  camera.intrinsics.cx = 31.3;  // no quad edge falls on a pixel sample in either convention
  camera.intrinsics.cy = 23.3;
  camera.intrinsics.width = 64;
  camera.intrinsics.height = 48;
  camera.depth_scale = 0.1;
  return camera;
}

/// Writes the analytic scene as `scenes` does (SceneWriter) into DATASET/train_pbr/000000 with
/// the BOP files under `pixels`; returns DATASET.
fs::path write_analytic_split(const fs::path& root, PixelConvention pixels) {
  const fs::path dataset = root / "dataset";
  ObjectDb db;
  db.add(test::make_model(1, test::make_quad(-150, -150, 0, 150), 4));
  db.add(test::make_model(2, test::make_quad(-240, -240, 240, 240), 4));
  db.add(test::make_model(3, test::make_box(40, 40, 40), 4));
  db.save(dataset / "models");
  const ObjectDb loaded = ObjectDb::load(dataset / "models");
  LabelRenderer renderer(loaded);
  const int distractor = renderer.add_extra_mesh(test::make_quad(60, 60, 240, 240));
  std::vector<ExtraInstance> extras(1);
  extras[0].mesh = distractor;
  extras[0].cam_from_obj.t_mm = Eigen::Vector3d(0, 0, 450);

  const ImageCamera camera = analytic_camera();
  write_camera_json(dataset / "camera.json", camera);
  SceneWriter writer(dataset / kSplit, 0);
  FrameRecord frame;
  frame.im_id = 0;
  frame.camera = camera;
  frame.gt = {instance_at(1, 0, 0, 500), instance_at(2, 0, 0, 510), instance_at(3, 0, 0, 600)};
  frame.rendered = renderer.render(camera.intrinsics, frame.gt, {}, extras);
  set_bop_visibility(renderer, extras, pixels, frame);
  writer.add_frame(frame);
  writer.finish();
  return dataset;
}

ScenePaths scene0(const fs::path& dataset) {
  ScenePaths paths;
  paths.dir = dataset / kSplit / "000000";
  return paths;
}

/// Image u of camera x = x_mm at depth z_mm under the camera above.
double image_u(double x_mm, double z_mm) {
  return 31.3 + 50 * x_mm / z_mm;
}

int first_column(const cv::Mat& mask, int row) {
  for (int u = 0; u < mask.cols; ++u) {
    if (mask.at<uint8_t>(row, u)) return u;
  }
  return -1;
}

int last_column(const cv::Mat& mask, int row) {
  for (int u = mask.cols - 1; u >= 0; --u) {
    if (mask.at<uint8_t>(row, u)) return u;
  }
  return -1;
}

VerifyResult verify_split(const fs::path& dataset, PixelConvention pixels,
                          VisibilityMode visibility = VisibilityMode::kBop19) {
  VerifyOptions options;
  options.dataset_dir = dataset;
  options.split = kSplit;
  options.bop_pixels = pixels;
  options.visibility = visibility;
  return DatasetVerifier(options).run();
}

const CheckRow& row(const VerifyResult& result, const std::string& prefix) {
  for (const CheckRow& r : result.rows) {
    if (r.name.rfind(prefix + " ", 0) == 0) return r;
  }
  throw std::runtime_error("no row " + prefix);
}

TEST(BopFiles, MaskVisibFollowsBop19AgainstTheCleanDepthAndTheLabelFileKeepsThePartition) {
  const fs::path dataset = write_analytic_split(test::fresh_temp_dir(), PixelConvention::kOpenCv);
  const ScenePaths paths = scene0(dataset);
  const cv::Mat front = read_image(paths.mask_visib(0, 0));
  const cv::Mat back = read_image(paths.mask_visib(0, 1));
  const cv::Mat box = read_image(paths.mask_visib(0, 2));
  const LabelImage labels = read_label_exr(paths.labels(0));
  // (20, 20): behind the front quad, 10 mm -> visible by bop19; the label file says front.
  EXPECT_EQ(front.at<uint8_t>(20, 20), 255);
  EXPECT_EQ(back.at<uint8_t>(20, 20), 255);
  EXPECT_EQ(labels.instance[20 * 64 + 20], 1u);
  // (50, 40): behind the distractor, 60 mm -> hidden; the label file says no instance.
  EXPECT_EQ(back.at<uint8_t>(40, 50), 0);
  EXPECT_EQ(labels.instance[40 * 64 + 50], 0u);
  // (40, 10): the back quad in the open.
  EXPECT_EQ(back.at<uint8_t>(10, 40), 255);
  EXPECT_EQ(labels.instance[10 * 64 + 40], 2u);
  EXPECT_EQ(cv::countNonZero(box), 0) << "the box is 90 mm behind the back quad";

  const SceneGtInfo info = read_scene_gt_info(paths.scene_gt_info());
  const std::vector<GtInfo>& gt = info.at(0);
  ASSERT_EQ(gt.size(), 3u);
  EXPECT_EQ(gt[1].px_count_visib, cv::countNonZero(back));
  // The front quad's whole silhouette is visible: hidden pixels of the back quad behind it are
  // counted as visible too, so px_count_visib of the back quad exceeds its partition share.
  int back_in_partition = 0;
  for (uint32_t id : labels.instance) back_in_partition += id == 2;
  EXPECT_GT(gt[1].px_count_visib, back_in_partition + 100);
}

TEST(BopFiles, AFullyHiddenInstanceHasNoBoxesButKeepsItsSilhouette) {
  const fs::path dataset = write_analytic_split(test::fresh_temp_dir(), PixelConvention::kOpenCv);
  const ScenePaths paths = scene0(dataset);
  const GtInfo box = read_scene_gt_info(paths.scene_gt_info()).at(0).at(2);
  EXPECT_EQ(box.px_count_visib, 0);
  EXPECT_GT(box.px_count_all, 0);
  EXPECT_EQ(box.visib_fract, 0.0);
  // calc_gt_info.py: bbox_obj and bbox_visib are [-1, -1, -1, -1] without visible pixels ...
  EXPECT_EQ(box.bbox_obj, (std::array<int, 4>{-1, -1, -1, -1}));
  EXPECT_EQ(box.bbox_visib, (std::array<int, 4>{-1, -1, -1, -1}));
  // ... while mask/ keeps the amodal silhouette (20 mm half-size at 620 mm: about 3 px).
  const cv::Mat mask = read_image(paths.mask(0, 2));
  EXPECT_EQ(cv::countNonZero(mask), box.px_count_all);
  // A visible instance keeps its box: the back quad's edges +-240 mm at 510 mm are at
  // u = 31.3 -+ 23.53 and v = 23.3 -+ 23.53: columns 8..54, rows 0..46.
  const GtInfo back = read_scene_gt_info(paths.scene_gt_info()).at(0).at(1);
  EXPECT_EQ(back.bbox_obj, (std::array<int, 4>{8, 0, 46, 46}));
}

TEST(BopFiles, TheToolkitsPixelConventionSamplesHalfAPixelOn) {
  const fs::path root = test::fresh_temp_dir();
  const fs::path opencv = write_analytic_split(root / "opencv", PixelConvention::kOpenCv);
  const fs::path toolkit = write_analytic_split(root / "toolkit", PixelConvention::kBopToolkit);
  const cv::Mat a = read_image(scene0(opencv).mask(0, 0));
  const cv::Mat b = read_image(scene0(toolkit).mask(0, 0));
  // Front quad edges x = -150 and 0 at z = 500: u = 16.3 and 31.3. Pixel u samples u (OpenCV)
  // or u + 0.5 (the toolkit): columns 17..31 against 16..30.
  ASSERT_NEAR(image_u(-150, 500), 16.3, 1e-9);
  for (int v : {10, 24, 30}) {
    EXPECT_EQ(first_column(a, v), 17) << v;
    EXPECT_EQ(last_column(a, v), 31) << v;
    EXPECT_EQ(first_column(b, v), 16) << v;
    EXPECT_EQ(last_column(b, v), 30) << v;
  }
  // The label files do not change with the BOP files' convention.
  EXPECT_EQ(test::read_tree(scene0(opencv).dir / "labels"),
            test::read_tree(scene0(toolkit).dir / "labels"));
  EXPECT_EQ(test::read_tree(scene0(opencv).dir / "depth"),
            test::read_tree(scene0(toolkit).dir / "depth"));
}

TEST(BopFiles, VerifyChecksTheRuleAndTheConventionTheFilesWereWrittenWith) {
  const fs::path root = test::fresh_temp_dir();
  const fs::path opencv = write_analytic_split(root / "opencv", PixelConvention::kOpenCv);
  const fs::path toolkit = write_analytic_split(root / "toolkit", PixelConvention::kBopToolkit);
  EXPECT_TRUE(verify_split(opencv, PixelConvention::kOpenCv).passed());
  EXPECT_TRUE(verify_split(toolkit, PixelConvention::kBopToolkit).passed());
  const VerifyResult mismatched = verify_split(toolkit, PixelConvention::kOpenCv);
  EXPECT_GT(row(mismatched, "4a").failures, 0);
  EXPECT_GT(row(mismatched, "4c").failures, 0);
  EXPECT_GT(row(mismatched, "5").failures, 0);
  EXPECT_EQ(row(mismatched, "1").failures, 0) << "the label files are the same";
  // The old rule (the instance-id partition) no longer passes as BOP's.
  const VerifyResult partition =
      verify_split(opencv, PixelConvention::kOpenCv, VisibilityMode::kPartition);
  EXPECT_GT(row(partition, "4a").failures, 0);
  EXPECT_EQ(row(partition, "4c").failures, 0);
}

TEST(BopFiles, LabelsOnTheSplitWritesTheSameMaskVisibAndSceneGtInfo) {
  const fs::path root = test::fresh_temp_dir();
  for (const PixelConvention pixels : {PixelConvention::kOpenCv, PixelConvention::kBopToolkit}) {
    const std::string name = pixel_convention_name(pixels);
    const fs::path dataset = write_analytic_split(root / name, pixels);
    const ScenePaths paths = scene0(dataset);
    const auto masks = test::read_tree(paths.dir / "mask");
    const auto visible = test::read_tree(paths.dir / "mask_visib");
    const std::string info = read_file(paths.scene_gt_info());
    LabelsDatasetOptions options;
    options.dataset_dir = dataset;
    options.split = kSplit;
    options.overwrite = true;
    options.bop_pixels = pixels;
    EXPECT_EQ(label_dataset(options).images_bop19, 1) << name;
    EXPECT_EQ(test::read_tree(paths.dir / "mask"), masks) << name;
    EXPECT_EQ(test::read_tree(paths.dir / "mask_visib"), visible) << name;
    EXPECT_EQ(read_file(paths.scene_gt_info()), info) << name;
    // verify agrees with both: its rule (4a) and scene_gt_info (5) pass on labels' files.
    const VerifyResult result = verify_split(dataset, pixels);
    EXPECT_EQ(row(result, "4a").failures, 0) << name;
    EXPECT_EQ(row(result, "5").failures, 0) << name;
  }
}

}  // namespace
}  // namespace rdpn
