// Real data: the 100 LM-O test frames of ../shared/data/lmo/conformance with BOP's own
// scene_gt_info.json. Rendering the GT poses of the real models must reproduce BOP's
// px_count_all and bbox_obj: to within the half-pixel difference of the two pixel conventions
// under the project's (OpenCV's), and to within the rasterisation of triangle edges under
// bop_toolkit's own (geometry/pixel_convention.h), with which calc_gt_info.py made the files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "render/geometry/pixel_convention.h"
#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "tests/render/test_paths.h"

namespace rdpn {
namespace {

/// How the rendered silhouettes of the conformance frames compare with BOP's scene_gt_info.
struct Conformance {
  int instances = 0;
  int empty_mismatches = 0;              // BOP's px_count_all 0 and ours not, or the other way
  std::vector<int> px_count_all_errors;  // |ours - BOP's|, instances with BOP's > 0
  double median_relative = 0;            // of |ours - BOP's| / BOP's
  double worst_relative = 0;
  int boxes = 0;         // instances with BOP's bbox_obj set (px_count_visib > 0)
  int boxes_exact = 0;   // ours equal
  int boxes_1px = 0;     // ours within 1 px on every side
  int exact_counts = 0;  // px_count_all equal
  int worst_count = 0;   // px
};

Conformance measure(PixelConvention pixels) {
  const auto scene_dir = test::lmo_dir() / "conformance" / "test" / "000002";
  const ImageCamera dataset_camera =
      read_camera_json(test::lmo_dir() / "conformance" / "camera.json");
  const int width = dataset_camera.intrinsics.width, height = dataset_camera.intrinsics.height;
  const SceneGt gt = read_scene_gt(scene_dir / "scene_gt.json");
  const SceneCamera cameras = read_scene_camera(scene_dir / "scene_camera.json", width, height);
  const SceneGtInfo expected = read_scene_gt_info(scene_dir / "scene_gt_info.json");
  const ObjectDb db = ObjectDb::load(test::lmo_dir() / "models", 32);
  const LabelRenderer renderer(db);
  EXPECT_EQ(gt.size(), 100u);

  Conformance c;
  std::vector<double> relative_errors;
  for (const auto& [im_id, instances_gt] : gt) {
    const RenderedFrame frame =
        renderer.render(sampling_camera(cameras.at(im_id).intrinsics, pixels), instances_gt);
    const std::vector<GtInfo>& bop = expected.at(im_id);
    EXPECT_EQ(bop.size(), instances_gt.size()) << "im " << im_id;
    for (size_t k = 0; k < std::min(bop.size(), instances_gt.size()); ++k) {
      ++c.instances;
      const AmodalSilhouette& ours = frame.amodal[k];
      if (bop[k].px_count_all == 0 || ours.px_count_all == 0) {
        c.empty_mismatches += bop[k].px_count_all != ours.px_count_all;
        continue;
      }
      const int error = std::abs(ours.px_count_all - bop[k].px_count_all);
      c.px_count_all_errors.push_back(error);
      c.exact_counts += error == 0;
      c.worst_count = std::max(c.worst_count, error);
      const double relative = error / static_cast<double>(bop[k].px_count_all);
      relative_errors.push_back(relative);
      c.worst_relative = std::max(c.worst_relative, relative);
      if (bop[k].bbox_obj[0] == -1) continue;  // BOP: nothing visible in the real depth
      ++c.boxes;
      int worst_side = 0;
      for (int s = 0; s < 4; ++s) {
        worst_side = std::max(worst_side, std::abs(ours.bbox_obj[s] - bop[k].bbox_obj[s]));
      }
      c.boxes_exact += worst_side == 0;
      c.boxes_1px += worst_side <= 1;
    }
  }
  EXPECT_FALSE(relative_errors.empty());
  if (relative_errors.empty()) return c;
  std::nth_element(relative_errors.begin(), relative_errors.begin() + relative_errors.size() / 2,
                   relative_errors.end());
  c.median_relative = relative_errors[relative_errors.size() / 2];
  std::printf(
      "LM-O conformance (%s pixels): %d instances, px_count_all exact for %.1f %%, median "
      "relative error %.4f %%, worst %.3f %% (%d px); bbox_obj exact %.2f %%, within 1 px "
      "%.2f %% of %d\n",
      pixel_convention_name(pixels), c.instances,
      100.0 * c.exact_counts / c.px_count_all_errors.size(), 100 * c.median_relative,
      100 * c.worst_relative, c.worst_count, 100.0 * c.boxes_exact / c.boxes,
      100.0 * c.boxes_1px / c.boxes, c.boxes);
  return c;
}

TEST(LmoConformance, PxCountAllAndBboxObjMatchBopWithinHalfAPixel) {
  RDPN_SKIP_WITHOUT_LMO();
  const Conformance c = measure(PixelConvention::kOpenCv);
  EXPECT_EQ(c.instances, 778);
  EXPECT_EQ(c.empty_mismatches, 0);
  EXPECT_LE(c.median_relative, 0.005);  // measured 0.139 %
  EXPECT_GE(c.boxes_1px, 0.95 * c.boxes);
}

TEST(LmoConformance, TheToolkitsPixelConventionReproducesBopsPxCountAllAndBboxObj) {
  RDPN_SKIP_WITHOUT_LMO();
  const Conformance c = measure(PixelConvention::kBopToolkit);
  EXPECT_EQ(c.instances, 778);
  EXPECT_EQ(c.empty_mismatches, 0);
  // What is left is OpenGL's rasterisation against ray casting on triangle edges: measured
  // 81.9 % of the counts exact, the worst 3 px; 99.87 % of the boxes exact, the rest 1 px off.
  EXPECT_GE(c.exact_counts, 0.75 * c.px_count_all_errors.size());
  EXPECT_LE(c.worst_count, 4);
  EXPECT_GE(c.boxes_exact, 0.99 * c.boxes);
  EXPECT_EQ(c.boxes_1px, c.boxes);
}

}  // namespace
}  // namespace rdpn
