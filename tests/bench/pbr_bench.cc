// Benchmark of the PBR renderer on the 8 LM-O models at 640 x 480: the first frame of the LM-O
// conformance scene 000002 (real GT poses) plus a floor (a plane fitted under the objects), with
// random object materials, a procedural floor texture, an area light, a point light and an
// environment term. Prints frames per second of:
//   labels     LabelRenderer::render of the same frame (default options: label maps and amodal
//              silhouettes, the full label pass): the reference of the ratios
//   labels-am  the same without amodal silhouettes
//   pbr N      PbrRenderer::render at N samples per pixel (direct light, shadow rays)
//   pbr N+b    the same with one bounce of indirect light
//   ... ad     the same with adaptive sampling (noise threshold 0.01, at most N samples)
// and each one's time relative to `labels`, all measured in this one run (median over rounds, all
// variants back to back in every round), and the process CPU time per frame (all threads: steadier
// than wall time on a shared machine).
//   rdpn_bench_pbr [lmo_dir=../shared/data/lmo] [threads=2] [rounds=5] [out_dir]
// With out_dir, the 16 spp image (and the 50 spp one with a bounce) are written there as PNG.
#include <tbb/global_control.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "render/appearance/materials.h"
#include "render/appearance/pbr_renderer.h"
#include "render/io/bop_io.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "tests/bench/bench_stats.h"
#include "tests/bench/lmo_bench_scene.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const fs::path lmo = argc > 1 ? fs::path(argv[1]) : fs::path("../shared/data/lmo");
  const int threads = argc > 2 ? std::stoi(argv[2]) : 2;
  const int rounds = argc > 3 ? std::stoi(argv[3]) : 5;
  const fs::path out_dir = argc > 4 ? fs::path(argv[4]) : fs::path();
  if (!fs::exists(lmo / "models" / "models_info.json")) {
    std::fprintf(stderr, "pbr_bench: no LM-O models under %s\n", lmo.c_str());
    return 2;
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const rdpn::bench::LmoBenchScene scene(lmo, false);
  const rdpn::LabelRenderer& labels = *scene.labels;
  const rdpn::PbrRenderer& pbr = *scene.pbr;
  const int im_id = scene.im_id;
  const std::vector<rdpn::GtInstance>& instances = scene.instances;
  const rdpn::Intrinsics& camera = scene.camera;
  const std::vector<rdpn::ExtraInstance>& extras = scene.extras;
  const std::vector<rdpn::Material>& materials = scene.materials;
  const rdpn::Lighting& lighting = scene.lighting;

  struct Variant {
    std::string name;
    std::function<void()> run;
    std::vector<double> seconds;
    std::vector<double> cpu_seconds;
    int repeats = 1;  // runs per round (the short label passes: more, for a stable median)
  };
  rdpn::LabelPassOptions no_amodal;
  no_amodal.amodal = false;
  std::vector<Variant> variants = {
      {"labels", [&] { labels.render(camera, instances, {}, extras); }, {}, {}, 10},
      {"labels-am", [&] { labels.render(camera, instances, no_amodal, extras); }, {}, {}, 10},
  };
  auto add_pbr = [&](int spp, bool bounce, float adaptive) {
    rdpn::PbrOptions options;
    options.samples_per_pixel = spp;
    options.indirect_bounce = bounce;
    options.adaptive_threshold = adaptive;
    const std::string name =
        "pbr " + std::to_string(spp) + (bounce ? "+b" : "") + (adaptive > 0 ? " ad" : "");
    const bool save = !out_dir.empty() && (spp == 16 || spp == 50);
    variants.push_back({name,
                        [&, options, name, save] {
                          const cv::Mat bgr = pbr.render(camera, instances, extras, materials,
                                                         lighting, options, 1);
                          if (save) {
                            std::string file = name;
                            std::replace(file.begin(), file.end(), ' ', '_');
                            std::replace(file.begin(), file.end(), '+', '_');
                            cv::imwrite((out_dir / (file + ".png")).string(), bgr);
                          }
                        },
                        {},
                        {},
                        1});
  };
  for (int spp : {1, 4, 16}) add_pbr(spp, false, 0.f);
  add_pbr(16, true, 0.f);
  add_pbr(50, true, 0.f);
  // Adaptive sampling at a threshold like Cycles' (BlenderProc's 0.01).
  add_pbr(16, false, 0.01f);
  add_pbr(50, true, 0.01f);
  if (!out_dir.empty()) fs::create_directories(out_dir);

  for (int round = 0; round < rounds; ++round) {
    for (Variant& variant : variants) {
      const auto start = Clock::now();
      const std::clock_t cpu_start = std::clock();
      variant.run();
      variant.cpu_seconds.push_back(static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
      variant.seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    }
  }
  const double base = rdpn::bench::median(variants[0].seconds);
  std::printf(
      "PBR benchmark: LM-O conformance scene 000002 im %d (%zu objects + floor, 640 x 480), "
      "%d threads, %d rounds\n",
      im_id, instances.size(), threads, rounds);
  std::printf("%-12s %10s %10s %14s %14s\n", "pass", "frames/s", "ms/frame", "time / labels",
              "CPU ms/frame");
  for (const Variant& variant : variants) {
    const double seconds = rdpn::bench::median(variant.seconds);
    std::printf("%-12s %10.2f %10.1f %14.1f %14.1f\n", variant.name.c_str(), 1.0 / seconds,
                1000.0 * seconds, seconds / base,
                1000.0 * rdpn::bench::median(variant.cpu_seconds));
  }
  return 0;
}
