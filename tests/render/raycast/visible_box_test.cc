// visible_box: the bounding rectangle of an instance's visible pixels, traced from the outside in,
// is the bounding rectangle of that instance's pixels in the whole label pass, in the whole image
// and in windows that cut it.
#include "render/raycast/visible_box.h"

#include <gtest/gtest.h>

#include <climits>

#include "render/raycast/label_renderer.h"
#include "render/util/error.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_scenes.h"

namespace rdpn {
namespace {

// The bounding rectangle of the label pass's pixels of instance id (1-based) inside `rect`.
cv::Rect labelled_box(const LabelImage& labels, uint32_t id, const PixelRect& rect) {
  int u0 = INT_MAX, v0 = INT_MAX, u1 = -1, v1 = -1;
  for (int v = std::max(rect.v0, 0); v < std::min(rect.v1, labels.height); ++v) {
    for (int u = std::max(rect.u0, 0); u < std::min(rect.u1, labels.width); ++u) {
      if (labels.instance[static_cast<size_t>(v) * labels.width + u] != id) continue;
      u0 = std::min(u0, u);
      u1 = std::max(u1, u);
      v0 = std::min(v0, v);
      v1 = std::max(v1, v);
    }
  }
  if (u1 < 0) return {};
  return {u0, v0, u1 - u0 + 1, v1 - v0 + 1};
}

TEST(VisibleBox, IsTheBoxOfTheLabelPassPixelsInTheImageAndInWindows) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_box(80, 50, 30), 8));
  db.add(test::make_model(2, test::make_uv_sphere(45, 96, 48), 8));
  db.add(test::make_model(3, test::make_box(120, 40, 40), 8));
  const LabelRenderer renderer(db);
  const Intrinsics camera = Intrinsics::lmo();
  test::FlyingSceneOptions options;
  options.objects_min = 4;
  options.objects_max = 6;
  LabelPassOptions pass;
  pass.amodal = false;
  int compared = 0, occluded = 0, empty = 0, cut = 0;
  for (int scene_id = 0; scene_id < 4; ++scene_id) {
    const std::vector<GtInstance> gt =
        test::sample_flying_scene(db, options, 9, scene_id).ground_truth(0);
    const RenderedFrame frame = renderer.render(camera, gt, pass);
    const FrameScene scene = renderer.frame_scene(gt);
    for (int i = 0; i < static_cast<int>(gt.size()); ++i) {
      const uint32_t id = static_cast<uint32_t>(i) + 1;
      const PixelRect image{0, 0, camera.width, camera.height};
      // The whole image, and windows: the left half, a band through the middle, one corner.
      for (const PixelRect& rect : {image, PixelRect{0, 0, 320, 480}, PixelRect{0, 200, 640, 281},
                                    PixelRect{300, 240, 640, 480}}) {
        const cv::Rect expected = labelled_box(frame.labels, id, rect);
        const cv::Rect found = visible_box(scene, camera, rect, i);
        EXPECT_EQ(found, expected)
            << "scene " << scene_id << " instance " << i << " rect " << rect.u0 << ", " << rect.v0;
        ++compared;
        empty += expected.empty();
        if (rect.u0 == 0 && rect.v0 == 0 && rect.u1 == 640 && rect.v1 == 480) continue;
        cut += !expected.empty() && expected != labelled_box(frame.labels, id, image);
      }
      // Occluded: its box in the image alone is larger than with the others in front.
      const FrameScene alone(renderer.caster(), renderer.mesh_instances(gt), i);
      if (visible_box(alone, camera, image, i).area() >
          labelled_box(frame.labels, id, image).area())
        ++occluded;
    }
  }
  EXPECT_GE(compared, 4 * 3 * 4);  // 4 scenes x 3 objects x 4 rects
  EXPECT_GT(occluded, 0) << "no instance's box was cut by another in front";
  EXPECT_GT(empty, 0) << "no window missed an instance";
  EXPECT_GT(cut, 0) << "no window cut an instance";
}

TEST(VisibleBox, RefusesAWindowOffThePackets) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_box(80, 50, 30), 8));
  const LabelRenderer renderer(db);
  const std::vector<GtInstance> gt = {test::instance_at(1, 0, 0, 600)};
  const FrameScene scene = renderer.frame_scene(gt);
  EXPECT_THROW(visible_box(scene, Intrinsics::lmo(), PixelRect{2, 0, 100, 100}, 0), InternalError);
}

}  // namespace
}  // namespace rdpn
