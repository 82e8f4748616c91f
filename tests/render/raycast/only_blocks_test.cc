// LabelPassOptions::only_blocks: a pass over some 4 x 4 blocks of the image gives, at every pixel
// of those blocks, the labels of the whole pass bit for bit, and background everywhere else.
#include <gtest/gtest.h>

#include <cstring>

#include "render/raycast/label_renderer.h"
#include "render/util/error.h"
#include "render/util/random.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_scenes.h"

namespace rdpn {
namespace {

TEST(OnlyBlocks, TracedBlocksHoldTheWholePassLabelsAndTheRestIsBackground) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_box(80, 50, 30), 32));
  db.add(test::make_model(2, test::make_uv_sphere(45, 96, 48), 32));
  db.add(test::make_model(3, test::make_box(120, 40, 40), 7));
  const LabelRenderer renderer(db);
  Intrinsics camera = Intrinsics::lmo();
  camera.width = 250;  // not a multiple of 4: a partial last block per band
  camera.height = 182;
  camera.cx = 124.5;
  camera.cy = 90.5;
  LabelPassOptions whole_pass;
  whole_pass.amodal = false;
  const int per_row = trace_blocks_per_row({0, 0, camera.width, camera.height});
  const int bands = trace_blocks_per_column({0, 0, camera.width, camera.height});
  test::FlyingSceneOptions scene_options;
  scene_options.distance_min_mm = scene_options.distance_max_mm = 700;
  size_t traced_labelled = 0, untraced_labelled_in_whole = 0;
  for (int scene = 0; scene < 3; ++scene) {
    const std::vector<GtInstance> gt =
        test::sample_flying_scene(db, scene_options, 5, scene).ground_truth(0);
    const RenderedFrame whole = renderer.render(camera, gt, whole_pass);
    std::vector<uint8_t> blocks(static_cast<size_t>(per_row) * bands);
    Rng rng(17, static_cast<uint64_t>(scene));
    for (uint8_t& b : blocks) b = rng.uniform(0, 1) < 0.3 ? 1 : 0;
    LabelPassOptions some = whole_pass;
    some.only_blocks = &blocks;
    const RenderedFrame part = renderer.render(camera, gt, some);
    ASSERT_EQ(part.labels.width, camera.width);
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        const size_t i = static_cast<size_t>(v) * camera.width + u;
        const bool traced = blocks[static_cast<size_t>(v / 4) * per_row + u / 4] != 0;
        const LabelImage& a = part.labels;
        const LabelImage& b = whole.labels;
        if (!traced) {
          ASSERT_EQ(a.instance[i], 0u) << u << ", " << v;
          ASSERT_EQ(a.depth_mm[i], 0.f) << u << ", " << v;
          ASSERT_EQ(a.obj_x[i], 0.f);
          untraced_labelled_in_whole += b.instance[i] != 0;
          continue;
        }
        ASSERT_EQ(a.instance[i], b.instance[i]) << u << ", " << v;
        ASSERT_EQ(a.region[i], b.region[i]) << u << ", " << v;
        for (const auto map :
             {&LabelImage::depth_mm, &LabelImage::obj_x, &LabelImage::obj_y, &LabelImage::obj_z,
              &LabelImage::res_x, &LabelImage::res_y, &LabelImage::res_z}) {
          ASSERT_EQ(std::memcmp(&(a.*map)[i], &(b.*map)[i], sizeof(float)), 0) << u << ", " << v;
        }
        traced_labelled += a.instance[i] != 0;
      }
    }
  }
  // Not vacuous: both kinds of block cover objects.
  EXPECT_GT(traced_labelled, 1000u);
  EXPECT_GT(untraced_labelled_in_whole, 1000u);
}

TEST(OnlyBlocks, AWrongBlockCountOrAmodalSilhouettesAreRefused) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_box(80, 50, 30), 32));
  const LabelRenderer renderer(db);
  const Intrinsics camera = Intrinsics::lmo();
  const std::vector<GtInstance> gt = {test::instance_at(1, 0, 0, 600)};
  std::vector<uint8_t> blocks(10, 1);
  LabelPassOptions options;
  options.amodal = false;
  options.only_blocks = &blocks;
  EXPECT_THROW(renderer.render(camera, gt, options), InternalError);
  blocks.assign(static_cast<size_t>(160) * 120, 1);
  options.amodal = true;
  EXPECT_THROW(renderer.render(camera, gt, options), InternalError);
  options.amodal = false;
  EXPECT_GT(renderer.render(camera, gt, options).extent.begin.size(), 0u);
}

}  // namespace
}  // namespace rdpn
