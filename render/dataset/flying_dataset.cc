#include "render/dataset/flying_dataset.h"

#include <tbb/parallel_for.h>

#include <atomic>

#include "render/appearance/shading.h"
#include "render/dataset/dataset_writer.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "render/util/progress.h"
#include "render/util/random.h"
#include "render/util/seeds.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

void render_scene(const LabelRenderer& renderer, const FlyingDatasetOptions& options,
                  const fs::path& split_dir, int scene_id, Progress* progress) {
  const SampledScene scene =
      sample_flying_scene(renderer.db(), options.scene, options.seed, scene_id);
  SceneWriter writer(split_dir, scene_id);
  for (int view = 0; view < static_cast<int>(scene.cam_from_world.size()); ++view) {
    FrameRecord frame;
    frame.im_id = view;
    frame.camera.intrinsics = options.camera;
    frame.camera.depth_scale = options.depth_scale;
    frame.camera.has_cam_from_world = true;
    frame.camera.cam_from_world = scene.cam_from_world[view];
    frame.gt = scene.ground_truth(view);
    frame.rendered = renderer.render(options.camera, frame.gt);
    const uint64_t background_seed = seeds::view(options.seed, scene_id, view);
    frame.rgb =
        shade_simple(renderer, options.camera, frame.gt, frame.rendered.hits, background_seed);
    writer.add_frame(frame);
    if (progress) progress->advance();
  }
  writer.finish();
}

}  // namespace

DatasetRunSummary render_flying_dataset(const FlyingDatasetOptions& options, Progress* progress) {
  if (options.scene_count < 0 || options.first_scene < 0) {
    throw_input_error(
        "scenes", "scene range", "non-negative first scene and count",
        std::to_string(options.first_scene) + " + " + std::to_string(options.scene_count));
  }
  const ObjectDb db = ObjectDb::load(options.models_dir, options.anchors_k);
  const LabelRenderer renderer(db);
  ensure_writable_directory(options.dataset_dir);
  ImageCamera dataset_camera;
  dataset_camera.intrinsics = options.camera;
  dataset_camera.depth_scale = options.depth_scale;
  write_camera_json(options.dataset_dir / "camera.json", dataset_camera);
  const fs::path split_dir = options.dataset_dir / options.split;
  ensure_writable_directory(split_dir);

  std::vector<int> pending;
  DatasetRunSummary summary;
  for (int scene_id = options.first_scene; scene_id < options.first_scene + options.scene_count;
       ++scene_id) {
    if (scene_is_complete(split_dir, scene_id)) {
      ++summary.scenes_skipped;
      if (progress) progress->advance(options.scene.views);
    } else {
      pending.push_back(scene_id);
    }
  }
  // Scenes are independent: their files depend only on (seed, scene id), never on the order or
  // the thread that renders them.
  tbb::parallel_for(size_t{0}, pending.size(), [&](size_t i) {
    render_scene(renderer, options, split_dir, pending[i], progress);
  });
  summary.scenes_rendered = static_cast<int>(pending.size());
  summary.images = summary.scenes_rendered * options.scene.views;
  return summary;
}

}  // namespace rdpn
