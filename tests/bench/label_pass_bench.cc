// Benchmark of the label pass on the 8 LM-O models at 640 x 480 (the real GT poses of the LM-O
// conformance frames). Prints frames per second of:
//   bare      Embree primary rays only (16-wide packets): the floor
//   bare-1    the same with single rays
//   labels    the label pass: depth, instance, object coordinates, region, residual
//   labels+am the label pass with the amodal silhouettes of every instance (the full pass)
//   bop19     mask_visib by BOP's bop19 rule (what `scenes` writes: hidden pixels traced alone)
//   partition mask_visib by the instance-id partition (what `scenes` wrote before), for reference
//   rgb       the simple shading of `scenes`' labels-only frames (render.mode: simple)
//   write     encoding and writing every file of a frame (depth, masks, labels EXR, rgb)
// Every figure is the median over rounds in which all variants run back to back, and the ratios
// to the floor are taken within this one run.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "render/appearance/shading.h"
#include "render/dataset/dataset_writer.h"
#include "render/dataset/visibility_masks.h"
#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "tests/bench/bench_stats.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const fs::path lmo = argc > 1 ? fs::path(argv[1]) : fs::path("../shared/data/lmo");
  const int threads = argc > 2 ? std::stoi(argv[2]) : 2;
  const int rounds = argc > 3 ? std::stoi(argv[3]) : 5;
  if (!fs::exists(lmo / "models" / "models_info.json")) {
    std::fprintf(stderr, "label_pass_bench: no LM-O models under %s\n", lmo.c_str());
    return 2;
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const rdpn::ObjectDb db = rdpn::ObjectDb::load(lmo / "models", 32);
  const rdpn::LabelRenderer renderer(db);
  const fs::path scene_dir = lmo / "conformance" / "test" / "000002";
  const rdpn::SceneGt gt = rdpn::read_scene_gt(scene_dir / "scene_gt.json");
  const rdpn::SceneCamera cameras =
      rdpn::read_scene_camera(scene_dir / "scene_camera.json", 640, 480);
  std::vector<std::pair<rdpn::Intrinsics, std::vector<rdpn::GtInstance>>> frames;
  for (const auto& [im_id, instances] : gt) {
    if (frames.size() == 20) break;
    frames.emplace_back(cameras.at(im_id).intrinsics, instances);
  }
  const fs::path out = fs::temp_directory_path() / "rdpn-label-bench";
  fs::remove_all(out);
  rdpn::ScenePaths paths{out};
  for (const char* sub : {"rgb", "depth", "mask", "mask_visib", "labels"}) {
    fs::create_directories(out / sub);
  }

  struct Variant {
    std::string name;
    std::function<void(size_t)> run;
    std::vector<double> fps;
  };
  rdpn::LabelPassOptions no_amodal;
  no_amodal.amodal = false;
  std::vector<rdpn::RenderedFrame> rendered(frames.size());
  std::vector<rdpn::FrameRecord> records(frames.size());
  std::vector<Variant> variants = {
      {"bare", [&](size_t i) { renderer.trace_primary(frames[i].first, frames[i].second); }, {}},
      {"bare-1",
       [&](size_t i) {
         renderer.trace_primary(frames[i].first, frames[i].second, rdpn::TraceMode::kSingle);
       },
       {}},
      {"labels",
       [&](size_t i) { renderer.render(frames[i].first, frames[i].second, no_amodal); },
       {}},
      {"labels+am",
       [&](size_t i) { rendered[i] = renderer.render(frames[i].first, frames[i].second); },
       {}},
      {"bop19",
       [&](size_t i) {
         rdpn::FrameRecord& record = records[i];
         record.im_id = static_cast<int>(i);
         record.camera.intrinsics = frames[i].first;
         record.gt = frames[i].second;
         record.rendered = rendered[i];
         rdpn::set_bop_visibility(renderer, {}, rdpn::PixelConvention::kOpenCv, record);
       },
       {}},
      {"partition",
       [&](size_t i) {
         rdpn::partition_masks(rendered[i].labels, static_cast<int>(frames[i].second.size()));
       },
       {}},
      {"rgb",
       [&](size_t i) {
         records[i].rgb =
             rdpn::shade_simple(renderer, frames[i].first, frames[i].second, rendered[i].hits, 1);
       },
       {}},
      {"write", [&](size_t i) { rdpn::write_frame_files(paths, records[i], {}); }, {}},
  };
  for (int round = 0; round < rounds; ++round) {
    for (Variant& variant : variants) {
      const auto start = Clock::now();
      for (size_t i = 0; i < frames.size(); ++i) variant.run(i);
      const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
      variant.fps.push_back(frames.size() / seconds);
    }
  }
  const double floor_fps = rdpn::bench::median(variants[0].fps);
  std::printf(
      "label pass benchmark: %zu LM-O frames (8 objects, 640 x 480), %d threads, %d rounds\n",
      frames.size(), threads, rounds);
  std::printf("%-10s %10s %10s %16s\n", "pass", "frames/s", "ms/frame", "time / bare pass");
  for (const Variant& variant : variants) {
    const double fps = rdpn::bench::median(variant.fps);
    std::printf("%-10s %10.1f %10.2f %16.2f\n", variant.name.c_str(), fps, 1000.0 / fps,
                floor_fps / fps);
  }
  // A labels-only frame of `scenes`: the full pass, mask_visib, the simple RGB, every file.
  double full = 0;
  for (const char* name : {"labels+am", "bop19", "rgb", "write"}) {
    for (const Variant& variant : variants) {
      if (variant.name == name) full += 1.0 / rdpn::bench::median(variant.fps);
    }
  }
  std::printf("everything (labels+am + bop19 + rgb + write): %.1f frames/s, %.2f x the bare pass\n",
              1.0 / full, full * floor_fps);
  fs::remove_all(out);
  return 0;
}
