// scene_gt_info on a hand-made truncated and occluded case with exact pixel answers.
#include <gtest/gtest.h>

#include "render/raycast/gt_info.h"
#include "render/raycast/label_renderer.h"
#include "tests/render/test_meshes.h"

namespace rdpn {
namespace {

// Camera with f = 500 px, principal point (0, 0): at z = 1000 mm one pixel is 2 mm, so a plate
// spanning x in [2 a, 2 b] mm covers the pixel centres u = ceil(a) .. floor(b).
Intrinsics plate_camera() {
  Intrinsics camera;
  camera.fx = camera.fy = 500;
  camera.cx = camera.cy = 0;
  camera.width = 64;
  camera.height = 48;
  return camera;
}

TEST(GtInfo, TruncatedAndOccludedPlates) {
  ObjectDb db;
  // Plate B: pixel edges u in [40.5, 80.5), v in [10.5, 30.5) at z = 1000: truncated at u = 64.
  db.add(test::make_model(1, test::make_quad(81, 21, 161, 61), 4));
  // Plate A in front (z = 500, 1 px = 1 mm): u in [30.5, 50.5), v in [5.5, 20.5).
  db.add(test::make_model(2, test::make_quad(30.5f, 5.5f, 50.5f, 20.5f), 4));
  const LabelRenderer renderer(db);
  const Intrinsics camera = plate_camera();
  GtInstance b{1, {}}, a{2, {}};
  b.cam_from_obj.t_mm = {0, 0, 1000};
  a.cam_from_obj.t_mm = {0, 0, 500};
  const RenderedFrame frame = renderer.render(camera, {b, a});
  const std::vector<GtInfo> info = compute_gt_info(frame, frame.labels.depth_mm);
  ASSERT_EQ(info.size(), 2u);

  // B: columns 41..80 and rows 11..30 on the canvas; columns 41..63 in the image.
  EXPECT_EQ(info[0].px_count_all, 40 * 20);
  EXPECT_EQ(info[0].bbox_obj, (std::array<int, 4>{41, 11, 39, 19}));
  EXPECT_EQ(info[0].px_count_valid, 23 * 20);
  // A hides columns 41..50 of rows 11..20 of B.
  EXPECT_EQ(info[0].px_count_visib, 23 * 20 - 10 * 10);
  EXPECT_EQ(info[0].bbox_visib, (std::array<int, 4>{41, 11, 22, 19}));
  EXPECT_DOUBLE_EQ(info[0].visib_fract, 360.0 / 800.0);

  // A: columns 31..50, rows 6..20, fully visible.
  EXPECT_EQ(info[1].px_count_all, 20 * 15);
  EXPECT_EQ(info[1].bbox_obj, (std::array<int, 4>{31, 6, 19, 14}));
  EXPECT_EQ(info[1].px_count_valid, 300);
  EXPECT_EQ(info[1].px_count_visib, 300);
  EXPECT_EQ(info[1].bbox_visib, info[1].bbox_obj);
  EXPECT_DOUBLE_EQ(info[1].visib_fract, 1.0);

  // The amodal mask of B holds its hidden pixels too; its visible mask does not.
  EXPECT_EQ(frame.amodal[0].mask.at<uint8_t>(15, 45), 255);
  EXPECT_EQ(frame.labels.instance[15 * 64 + 45], 2u);
}

TEST(GtInfo, ExtraGeometryOccludesWithoutLabels) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_quad(81, 21, 161, 61), 4));
  LabelRenderer renderer(db);
  // A unit quad scaled to plate A's size: extra geometry (a distractor), not ground truth.
  const int unit = renderer.add_extra_mesh(test::make_quad(0, 0, 1, 1));
  const Intrinsics camera = plate_camera();
  GtInstance b{1, {}};
  b.cam_from_obj.t_mm = {0, 0, 1000};
  ExtraInstance a;
  a.mesh = unit;
  a.cam_from_obj.t_mm = {30.5, 5.5, 500};
  a.scale = {20, 15, 1};
  const RenderedFrame frame = renderer.render(camera, {b}, {}, {a});
  const std::vector<GtInfo> info = compute_gt_info(frame, frame.labels.depth_mm);
  ASSERT_EQ(info.size(), 1u);
  EXPECT_EQ(info[0].px_count_all, 800);
  EXPECT_EQ(info[0].px_count_visib, 360);
  // Where the extra quad is in front: depth 500 mm, no instance, no region.
  const size_t pixel = 15 * 64 + 45;
  EXPECT_EQ(frame.labels.instance[pixel], 0u);
  EXPECT_EQ(frame.labels.region[pixel], 0u);
  EXPECT_FLOAT_EQ(frame.labels.depth_mm[pixel], 500.f);
  EXPECT_EQ(frame.hits[pixel].instance, 1);  // scene index: after the ground truth
  EXPECT_EQ(frame.amodal[0].mask.at<uint8_t>(15, 45), 255);
}

TEST(GtInfo, InvisibleInstanceHasEmptyBoxes) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_quad(-10, -10, 10, 10), 4));
  const LabelRenderer renderer(db);
  const Intrinsics camera = plate_camera();
  GtInstance behind{1, {}}, outside{1, {}};
  behind.cam_from_obj.t_mm = {0, 0, -500};        // behind the camera
  outside.cam_from_obj.t_mm = {100000, 0, 1000};  // far outside even the enlarged canvas
  const RenderedFrame frame = renderer.render(camera, {behind, outside});
  for (const GtInfo& info : compute_gt_info(frame, frame.labels.depth_mm)) {
    EXPECT_EQ(info.px_count_all, 0);
    EXPECT_EQ(info.px_count_visib, 0);
    EXPECT_EQ(info.bbox_obj, (std::array<int, 4>{-1, -1, -1, -1}));
    EXPECT_EQ(info.bbox_visib, (std::array<int, 4>{-1, -1, -1, -1}));
    EXPECT_EQ(info.visib_fract, 0.0);
  }
}

TEST(GtInfo, MaskBboxUsesMaxMinusMin) {
  cv::Mat mask = cv::Mat::zeros(10, 10, CV_8U);
  mask.at<uint8_t>(2, 3) = 255;
  EXPECT_EQ(mask_bbox(mask), (std::array<int, 4>{3, 2, 0, 0}));
  mask.at<uint8_t>(7, 8) = 255;
  EXPECT_EQ(mask_bbox(mask, 5, -1), (std::array<int, 4>{8, 1, 5, 5}));
}

}  // namespace
}  // namespace rdpn
