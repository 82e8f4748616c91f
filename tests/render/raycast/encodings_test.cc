// Label encodings on cluttered scenes: anchor + residual = object coordinates, region = nearest
// anchor, R * xyz + t = back-projected depth, visible masks partition the instance map.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include "render/io/label_file.h"
#include "render/raycast/gt_info.h"
#include "render/raycast/label_renderer.h"
#include "tests/render/labels_equal.h"
#include "tests/render/test_meshes.h"
#include "tests/render/test_paths.h"
#include "tests/render/test_scenes.h"

namespace rdpn {
namespace {
namespace fs = std::filesystem;

struct EncodingStats {
  size_t labelled = 0;
  size_t decode_mismatches = 0;
  size_t region_mismatches = 0;
  double worst_geometry_mm = 0;
  size_t partition_mismatches = 0;
};

EncodingStats check_frame(const ObjectDb& db, const Intrinsics& camera,
                          const std::vector<GtInstance>& gt, const RenderedFrame& frame) {
  EncodingStats stats;
  const LabelImage& labels = frame.labels;
  const std::vector<cv::Mat> visible = visible_masks(labels, static_cast<int>(gt.size()));
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const size_t i = static_cast<size_t>(v) * camera.width + u;
      const uint32_t id = labels.instance[i];
      int owners = 0;
      for (size_t k = 0; k < gt.size(); ++k) owners += visible[k].at<uint8_t>(v, u) ? 1 : 0;
      if (owners != (id ? 1 : 0) || (id && !visible[id - 1].at<uint8_t>(v, u))) {
        ++stats.partition_mismatches;
      }
      if (id == 0) continue;
      ++stats.labelled;
      const ObjectModel& model = db.at(gt[id - 1].obj_id);
      const Eigen::Vector3f xyz(labels.obj_x[i], labels.obj_y[i], labels.obj_z[i]);
      const Eigen::Vector3f residual(labels.res_x[i], labels.res_y[i], labels.res_z[i]);
      const uint32_t region = labels.region[i];
      if (region < 1 || static_cast<int>(region) > model.anchors.size()) {
        ++stats.region_mismatches;
        continue;
      }
      // Decoding is exact up to one float rounding of the subtraction.
      const Eigen::Vector3f decoded = model.anchors[region - 1] + residual;
      const float tolerance = 1e-6f * (1.f + xyz.cwiseAbs().maxCoeff());
      if ((decoded - xyz).cwiseAbs().maxCoeff() > tolerance) ++stats.decode_mismatches;
      if (model.anchors.nearest(xyz) + 1 != static_cast<int>(region)) ++stats.region_mismatches;
      const Eigen::Vector3d xyz_cam = gt[id - 1].cam_from_obj.apply(xyz.cast<double>());
      const Eigen::Vector3d back = camera.back_project(u, v, labels.depth_mm[i]);
      stats.worst_geometry_mm = std::max(stats.worst_geometry_mm, (xyz_cam - back).norm());
    }
  }
  return stats;
}

void expect_exact_encodings(const ObjectDb& db, int scenes, uint64_t seed) {
  const LabelRenderer renderer(db);
  const Intrinsics camera = Intrinsics::lmo();
  test::FlyingSceneOptions options;
  options.views = 2;
  size_t labelled = 0;
  const fs::path dir = test::fresh_temp_dir();
  uintmax_t compact_bytes = 0, plain_bytes = 0;
  for (int scene_id = 0; scene_id < scenes; ++scene_id) {
    const test::SampledScene scene = test::sample_flying_scene(db, options, seed, scene_id);
    for (int view = 0; view < options.views; ++view) {
      const std::vector<GtInstance> gt = scene.ground_truth(view);
      const RenderedFrame frame = renderer.render(camera, gt);
      const EncodingStats stats = check_frame(db, camera, gt, frame);
      labelled += stats.labelled;
      EXPECT_EQ(stats.decode_mismatches, 0u) << "scene " << scene_id << " view " << view;
      EXPECT_EQ(stats.region_mismatches, 0u) << "scene " << scene_id << " view " << view;
      EXPECT_LE(stats.worst_geometry_mm, 0.01) << "scene " << scene_id << " view " << view;
      EXPECT_EQ(stats.partition_mismatches, 0u) << "scene " << scene_id << " view " << view;
      // The compact label file gives back every map bit for bit, its residuals derived.
      const fs::path file = dir / ("compact_" + std::to_string(scene_id * 10 + view) + ".exr");
      write_label_exr(file, frame.labels, {}, LabelFormat::kCompact);
      write_label_exr(dir / "plain.exr", frame.labels, {}, LabelFormat::kPlain);
      compact_bytes += fs::file_size(file);
      plain_bytes += fs::file_size(dir / "plain.exr");
      const LabelImage read = read_label_exr(file, instance_anchors(db, gt));
      EXPECT_TRUE(test::labels_equal(read, frame.labels))
          << "scene " << scene_id << " view " << view;
    }
  }
  EXPECT_GT(labelled, 20000u) << "the scenes should show the objects";
  EXPECT_LT(2 * compact_bytes, plain_bytes) << "version 2 against version 1, bytes";
}

TEST(Encodings, ExactOnAnalyticMeshes) {
  ObjectDb db;
  db.add(test::make_model(1, test::make_box(80, 50, 30), 32));
  db.add(test::make_model(2, test::make_uv_sphere(45, 96, 48), 32));
  db.add(test::make_model(3, test::make_box(120, 40, 40), 7));
  db.add(test::make_model(4, test::make_uv_sphere(30, 48, 24), 64));
  expect_exact_encodings(db, 3, 7);
}

TEST(Encodings, ExactOnLmoModels) {
  RDPN_SKIP_WITHOUT_LMO();
  const ObjectDb db = ObjectDb::load(test::lmo_dir() / "models", 32);
  expect_exact_encodings(db, 2, 11);
}

}  // namespace
}  // namespace rdpn
