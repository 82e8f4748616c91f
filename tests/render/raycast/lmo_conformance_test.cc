// Real data: the 100 LM-O test frames of ../shared/data/lmo/conformance with BOP's own
// scene_gt_info.json. Rendering the GT poses of the real models must reproduce BOP's
// px_count_all and bbox_obj.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {

TEST(LmoConformance, PxCountAllAndBboxObjMatchBop) {
  RDPN_SKIP_WITHOUT_LMO();
  const auto scene_dir = test::lmo_dir() / "conformance" / "test" / "000002";
  const ImageCamera dataset_camera =
      read_camera_json(test::lmo_dir() / "conformance" / "camera.json");
  const int width = dataset_camera.intrinsics.width, height = dataset_camera.intrinsics.height;
  const SceneGt gt = read_scene_gt(scene_dir / "scene_gt.json");
  const SceneCamera cameras = read_scene_camera(scene_dir / "scene_camera.json", width, height);
  const SceneGtInfo expected = read_scene_gt_info(scene_dir / "scene_gt_info.json");
  const ObjectDb db = ObjectDb::load(test::lmo_dir() / "models", 32);
  const LabelRenderer renderer(db);
  ASSERT_EQ(gt.size(), 100u);

  std::vector<double> relative_errors;
  int instances = 0, bbox_within_1px = 0, visible_instances = 0;
  double worst_relative = 0;
  for (const auto& [im_id, instances_gt] : gt) {
    const RenderedFrame frame = renderer.render(cameras.at(im_id).intrinsics, instances_gt);
    const std::vector<GtInfo>& bop = expected.at(im_id);
    ASSERT_EQ(bop.size(), instances_gt.size()) << "im " << im_id;
    for (size_t k = 0; k < bop.size(); ++k) {
      ++instances;
      const AmodalSilhouette& ours = frame.amodal[k];
      if (bop[k].px_count_all == 0) {
        EXPECT_EQ(ours.px_count_all, 0) << "im " << im_id << " gt " << k;
        continue;
      }
      ++visible_instances;
      const double relative = std::abs(ours.px_count_all - bop[k].px_count_all) /
                              static_cast<double>(bop[k].px_count_all);
      relative_errors.push_back(relative);
      worst_relative = std::max(worst_relative, relative);
      int worst_side = 0;
      for (int c = 0; c < 4; ++c) {
        worst_side = std::max(worst_side, std::abs(ours.bbox_obj[c] - bop[k].bbox_obj[c]));
      }
      if (worst_side <= 1) ++bbox_within_1px;
    }
  }
  ASSERT_FALSE(relative_errors.empty());
  std::nth_element(relative_errors.begin(), relative_errors.begin() + relative_errors.size() / 2,
                   relative_errors.end());
  const double median = relative_errors[relative_errors.size() / 2];
  const double bbox_share = static_cast<double>(bbox_within_1px) / visible_instances;
  std::printf(
      "LM-O conformance: %d instances, median px_count_all relative error %.4f %%, worst "
      "%.3f %%, bbox_obj within 1 px: %.2f %%\n",
      instances, 100 * median, 100 * worst_relative, 100 * bbox_share);
  EXPECT_EQ(instances, 778);
  EXPECT_LE(median, 0.005);
  EXPECT_GE(bbox_share, 0.95);
}

}  // namespace
}  // namespace rdpn
