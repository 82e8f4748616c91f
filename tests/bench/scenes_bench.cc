// Benchmark of a recipe (default scenes/lmo_pbr.yaml, needs ../shared/data/lmo): frames per
// second with everything written (physics, label pass, PBR image at the recipe's samples per
// pixel, sensor noise, every file), against the labels-only frame of the same scenes (label pass
// with amodal masks, label files, masks and clean depth written), in one run.
//
//   rdpn_bench_scenes RECIPE [scenes=4] [views=recipe] [threads=2]
//
// Two measurements:
//   throughput  scenes rendered in parallel as `rdpn-render scenes` does (render_recipe_dataset)
//               vs. labels-only frames of the same scenes, also scenes in parallel;
//   stages      one scene at a time: physics + cameras, label pass, PBR, sensor noise, writing.
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "render/dataset/dataset_writer.h"
#include "render/dataset/recipe_dataset.h"
#include "render/scene/recipe_reader.h"
#include "render/util/error.h"
#include "tests/bench/bench_stats.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The labels-only frame: label pass + amodal masks, files without rgb, clean depth.
void write_labels_only_scene(const rdpn::RecipeRenderer& renderer, const rdpn::RecipeScene& scene,
                             const fs::path& split_dir) {
  rdpn::SceneWriter writer(split_dir, scene.scene_id);
  for (int view = 0; view < static_cast<int>(scene.cam_from_world.size()); ++view) {
    rdpn::FrameRecord frame;
    frame.im_id = view;
    frame.camera.intrinsics = renderer.recipe().camera.intrinsics;
    frame.camera.depth_scale = renderer.recipe().depth_scale;
    frame.camera.has_cam_from_world = true;
    frame.camera.cam_from_world = scene.cam_from_world[view];
    frame.gt = scene.ground_truth(view);
    frame.rendered = renderer.render_labels(scene, view);
    rdpn::set_bop_visibility(renderer.labels(), scene.extra_instances(view),
                             rdpn::PixelConvention::kOpenCv, frame);
    writer.add_frame(frame);
  }
  writer.finish();
}

}  // namespace

int main(int argc, char** argv) try {
  const fs::path recipe_file = argc > 1 ? fs::path(argv[1]) : fs::path("scenes/lmo_pbr.yaml");
  const int scenes = argc > 2 ? std::stoi(argv[2]) : 4;
  rdpn::Recipe recipe = rdpn::load_recipe(recipe_file);
  if (argc > 3 && std::stoi(argv[3]) > 0) recipe.views = std::stoi(argv[3]);
  const int threads = argc > 4 ? std::stoi(argv[4]) : 2;
  recipe.scenes = std::max(recipe.scenes, scenes);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const rdpn::Intrinsics& K = recipe.camera.intrinsics;
  std::printf("recipe %s: %d scenes x %d views, %d x %d, spp %d, %s, %d threads\n",
              recipe_file.c_str(), scenes, recipe.views, K.width, K.height,
              recipe.render.pbr_options.samples_per_pixel, recipe.render.pbr ? "pbr" : "simple",
              threads);
  const fs::path out = fs::temp_directory_path() / "rdpn-scenes-bench";
  fs::remove_all(out);

  // Throughput, everything written: what `rdpn-render scenes --recipe` does.
  rdpn::RecipeRunOptions run;
  run.dataset_dir = out / "full";
  run.last_scene = scenes - 1;
  Clock::time_point start = Clock::now();
  double cpu = rdpn::bench::cpu_seconds();
  rdpn::render_recipe_dataset(recipe, run);
  const double full_s = seconds_since(start), full_cpu = rdpn::bench::cpu_seconds() - cpu;
  const int images = scenes * recipe.views;

  // Labels-only frames of the same scenes (the scene sampling, physics included, timed apart).
  const rdpn::RecipeRenderer renderer(recipe);
  std::vector<rdpn::RecipeScene> sampled(scenes);
  start = Clock::now();
  cpu = rdpn::bench::cpu_seconds();
  tbb::parallel_for(0, scenes, [&](int s) { sampled[s] = renderer.sample_scene(s); });
  const double sample_s = seconds_since(start), sample_cpu = rdpn::bench::cpu_seconds() - cpu;
  start = Clock::now();
  cpu = rdpn::bench::cpu_seconds();
  tbb::parallel_for(0, scenes, [&](int s) {
    write_labels_only_scene(renderer, sampled[s], out / "labels" / recipe.split);
  });
  const double labels_s = seconds_since(start), labels_cpu = rdpn::bench::cpu_seconds() - cpu;
  std::printf("throughput (scenes in parallel):\n");
  std::printf("  everything written     %7.2f frames/s  (%.3f s/frame, physics included)\n",
              images / full_s, full_s / images);
  std::printf("  labels-only frame      %7.2f frames/s  (%.3f s/frame, physics excluded)\n",
              images / labels_s, labels_s / images);
  std::printf("  labels-only + physics  %7.2f frames/s\n", images / (labels_s + sample_s));
  std::printf("  ratio full / labels-only: %.1fx (%.1fx with physics in both)\n", full_s / labels_s,
              full_s / (labels_s + sample_s));
  std::printf(
      "CPU time (all threads): everything %.2f s/frame, labels-only %.3f s/frame, physics %.2f "
      "s/scene;\n  on %d idle cores that is %.2f vs %.1f frames/s (ratio %.1fx)\n",
      full_cpu / images, labels_cpu / images, sample_cpu / scenes, threads,
      threads * images / full_cpu, threads * images / labels_cpu, full_cpu / labels_cpu);

  // Stages, one scene at a time (parallel inside each stage), the first 5 views of each scene.
  const int stage_views = std::min(recipe.views, 5);
  double t_sample = 0, t_labels = 0, t_view = 0, t_write = 0;
  int removed = 0, kept_targets = 0;
  double physics_time = 0;
  for (int s = 0; s < scenes; ++s) {
    start = Clock::now();
    const rdpn::RecipeScene scene = renderer.sample_scene(s);
    t_sample += seconds_since(start);
    removed += scene.placement.removed;
    kept_targets += static_cast<int>(scene.obj_ids.size());
    physics_time += scene.placement.simulation.simulated_s;
    rdpn::SceneWriter writer(out / "stages" / recipe.split, s);
    for (int view = 0; view < stage_views; ++view) {
      start = Clock::now();
      renderer.render_labels(scene, view);
      t_labels += seconds_since(start);
      start = Clock::now();
      const rdpn::FrameRecord frame = renderer.render_view(scene, view);
      t_view += seconds_since(start);
      start = Clock::now();
      writer.add_frame(frame);
      t_write += seconds_since(start);
    }
    writer.finish();
  }
  const int stage_images = scenes * stage_views;
  std::printf("stages (one scene at a time, %d views each):\n", stage_views);
  std::printf(
      "  scene sampling + physics %7.1f ms/scene (%.2f s simulated), %.1f ms/frame at %d views\n",
      1e3 * t_sample / scenes, physics_time / scenes, 1e3 * t_sample / images, recipe.views);
  std::printf("  label pass + amodal      %7.1f ms/frame\n", 1e3 * t_labels / stage_images);
  std::printf("  labels + PBR + noise     %7.1f ms/frame (PBR + noise ~ %.1f ms)\n",
              1e3 * t_view / stage_images, 1e3 * (t_view - t_labels) / stage_images);
  std::printf("  writing every file       %7.1f ms/frame\n", 1e3 * t_write / stage_images);
  std::printf("  targets kept %.2f/scene, bodies removed %.2f/scene\n",
              double(kept_targets) / scenes, double(removed) / scenes);
  fs::remove_all(out);
  return 0;
} catch (const std::exception& error) {
  std::fprintf(stderr, "scenes_bench: %s\n", error.what());
  return 2;
}
