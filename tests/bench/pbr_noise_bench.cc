// Time against noise of the PBR image of a recipe's frames (default scenes/lmo_pbr.yaml, needs
// ../shared/data/lmo): for view 0 of the first `frames` scenes, renders a reference at `ref_spp`
// samples per pixel (no adaptive sampling) and each variant of the sampling options, and prints
// per frame and on average each variant's wall and CPU milliseconds and its RMSE against the
// reference (drawn with another seed) (8-bit display values, all pixels and channels, before sensor
// effects), with the time and RMSE ratios to the first variant, all measured in this one run.
//
//   rdpn_bench_pbr_noise [--recipe scenes/lmo_pbr.yaml] [--frames 4] [--threads 2]
//                        [--ref-spp 1024] [--rounds 3] [--out DIR] [--variant SPEC]...
//
// A variant SPEC is `name:key=value,...` over the recipe's render options, keys spp, adaptive
// (noise threshold, 0 = off), min (adaptive_min_samples), area (area_light_samples), shadows (0 /
// 1), cv (analytic_diffuse 0 / 1), sa (solid_angle_sampling 0 / 1), mis (specular_mis 0 / 1),
// prog (progressive_samples 0 / 1).
// Without
// --variant: `session15` (8 spp, no adaptive sampling: the lmo_pbr settings of session 15) and
// `recipe` (the recipe's own render options). Each variant's time is the median over rounds, all
// variants back to back in every round. --out writes, for the first frame, the reference, each
// variant and each one's absolute difference to the reference (x8) side by side as a PNG.
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "render/dataset/recipe_dataset.h"
#include "render/scene/recipe_reader.h"
#include "render/util/error.h"
#include "tests/bench/bench_stats.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Variant {
  std::string name;
  rdpn::PbrOptions options;
  std::vector<double> wall_ms, cpu_ms, rmse;  // per frame
  std::vector<double> edge_rmse, edge_share;  // on the silhouettes, per frame
};

// `name:key=value,...` applied on top of `base`.
Variant parse_variant(const std::string& spec, const rdpn::PbrOptions& base) {
  Variant v;
  v.options = base;
  const size_t colon = spec.find(':');
  v.name = spec.substr(0, colon);
  if (colon == std::string::npos) return v;
  std::stringstream pairs(spec.substr(colon + 1));
  std::string pair;
  while (std::getline(pairs, pair, ',')) {
    const size_t eq = pair.find('=');
    RDPN_CHECK(eq != std::string::npos)
        << "variant " << spec << ": expected key=value, found " << pair;
    const std::string key = pair.substr(0, eq);
    const double value = std::stod(pair.substr(eq + 1));
    if (key == "spp") {
      v.options.samples_per_pixel = static_cast<int>(value);
    } else if (key == "adaptive") {
      v.options.adaptive_threshold = static_cast<float>(value);
    } else if (key == "min") {
      v.options.adaptive_min_samples = static_cast<int>(value);
    } else if (key == "area") {
      v.options.area_light_samples = static_cast<int>(value);
    } else if (key == "shadows") {
      v.options.shadows = value != 0;
    } else if (key == "cv") {
      v.options.analytic_diffuse = value != 0;
    } else if (key == "sa") {
      v.options.solid_angle_sampling = value != 0;
    } else if (key == "mis") {
      v.options.specular_mis = value != 0;
    } else if (key == "prog") {
      v.options.progressive_samples = value != 0;
    } else {
      throw rdpn::Error("variant " + spec + ": unknown key " + key +
                        " (expected spp, adaptive, min, area, shadows, cv, sa, mis, prog)");
    }
  }
  return v;
}

// Root mean square difference of two CV_8UC3 images over all pixels and channels.
double rmse(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff.convertTo(diff, CV_64FC3);
  const cv::Scalar sq = cv::sum(diff.mul(diff));
  return std::sqrt((sq[0] + sq[1] + sq[2]) / (3.0 * static_cast<double>(a.total())));
}

// The same over the pixels where mask (CV_8U) is non-zero, and its share of the squared error.
double masked_rmse(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask, double& share) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff.convertTo(diff, CV_64FC3);
  const cv::Mat sq = diff.mul(diff);
  const cv::Scalar all = cv::sum(sq);
  cv::Scalar masked = cv::Scalar::all(0);
  for (int v = 0; v < a.rows; ++v) {
    for (int u = 0; u < a.cols; ++u) {
      if (!mask.at<uint8_t>(v, u)) continue;
      const cv::Vec3d& e = sq.at<cv::Vec3d>(v, u);
      masked[0] += e[0] + e[1] + e[2];
    }
  }
  const double total = all[0] + all[1] + all[2];
  share = total > 0 ? masked[0] / total : 0;
  const double count = 3.0 * cv::countNonZero(mask);
  return count > 0 ? std::sqrt(masked[0] / count) : 0;
}

// Pixels on a silhouette as the adaptive sampler sees them (pbr_renderer.h): a pixel-centre
// neighbour hits another instance, misses, or is more than 3 % nearer or farther.
cv::Mat silhouette_mask(const std::vector<rdpn::RayHit>& hits, int width, int height) {
  cv::Mat mask(height, width, CV_8U, cv::Scalar(0));
  auto at = [&](int u, int v) -> const rdpn::RayHit& {
    return hits[static_cast<size_t>(v) * width + u];
  };
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const rdpn::RayHit& c = at(u, v);
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int nu = u + du, nv = v + dv;
          if (nu < 0 || nv < 0 || nu >= width || nv >= height) continue;
          const rdpn::RayHit& n = at(nu, nv);
          const bool across =
              c.instance != n.instance || (c.hit() && std::abs(c.depth_mm - n.depth_mm) >
                                                          0.03f * std::min(c.depth_mm, n.depth_mm));
          if (across) mask.at<uint8_t>(v, u) = 1;
        }
      }
    }
  }
  return mask;
}

void write_side_by_side(const fs::path& file, const cv::Mat& reference,
                        const std::vector<cv::Mat>& images) {
  std::vector<cv::Mat> rows;
  for (const cv::Mat& image : images) {
    cv::Mat diff;
    cv::absdiff(image, reference, diff);
    diff *= 8;
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{reference, image, diff}, row);
    rows.push_back(row);
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  cv::imwrite(file.string(), sheet);
}

}  // namespace

int main(int argc, char** argv) try {
  fs::path recipe_file = "scenes/lmo_pbr.yaml";
  int frames = 4, threads = 2, ref_spp = 1024, rounds = 3;
  fs::path out_dir;
  std::vector<std::string> specs;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    RDPN_CHECK(i + 1 < argc) << flag << " needs a value";
    const std::string value = argv[++i];
    if (flag == "--recipe") {
      recipe_file = value;
    } else if (flag == "--frames") {
      frames = std::stoi(value);
    } else if (flag == "--threads") {
      threads = std::stoi(value);
    } else if (flag == "--ref-spp") {
      ref_spp = std::stoi(value);
    } else if (flag == "--rounds") {
      rounds = std::stoi(value);
    } else if (flag == "--out") {
      out_dir = value;
    } else if (flag == "--variant") {
      specs.push_back(value);
    } else {
      throw rdpn::Error("unknown flag " + flag);
    }
  }
  rdpn::Recipe recipe = rdpn::load_recipe(recipe_file);
  RDPN_CHECK(recipe.render.pbr) << recipe_file << " does not use PBR shading";
  recipe.scenes = std::max(recipe.scenes, frames);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const rdpn::PbrOptions recipe_options = recipe.render.pbr_options;
  if (specs.empty()) specs = {"session15:spp=8,adaptive=0,cv=0,sa=0,mis=0,prog=0", "recipe"};
  std::vector<Variant> variants;
  for (const std::string& spec : specs) variants.push_back(parse_variant(spec, recipe_options));
  rdpn::PbrOptions reference_options = recipe_options;
  reference_options.samples_per_pixel = ref_spp;
  reference_options.adaptive_threshold = 0.f;

  const rdpn::RecipeRenderer renderer(recipe);
  const rdpn::Intrinsics& K = recipe.camera.intrinsics;
  std::printf("recipe %s: view 0 of scenes 0..%d, %d x %d, reference %d spp, %d threads\n",
              recipe_file.c_str(), frames - 1, K.width, K.height, ref_spp, threads);
  for (int frame = 0; frame < frames; ++frame) {
    const rdpn::RecipeScene scene = renderer.sample_scene(frame);
    const rdpn::RenderedFrame labels = renderer.render_labels(scene, 0);
    // Another seed: the reference's samples are independent of the variants'.
    const cv::Mat reference =
        renderer.render_pbr(scene, 0, reference_options, &labels.hits, 0x5EEDull);
    std::vector<std::vector<double>> wall(variants.size()), cpu(variants.size());
    std::vector<cv::Mat> images(variants.size());
    for (int round = 0; round < rounds; ++round) {
      for (size_t v = 0; v < variants.size(); ++v) {
        const double cpu0 = rdpn::bench::cpu_seconds();
        const auto t0 = Clock::now();
        images[v] = renderer.render_pbr(scene, 0, variants[v].options, &labels.hits);
        wall[v].push_back(1e3 * std::chrono::duration<double>(Clock::now() - t0).count());
        cpu[v].push_back(1e3 * (rdpn::bench::cpu_seconds() - cpu0));
      }
    }
    const cv::Mat edges = silhouette_mask(labels.hits, K.width, K.height);
    std::printf("scene %d view 0 (%.1f %% of pixels on silhouettes):", frame,
                100.0 * cv::countNonZero(edges) / static_cast<double>(edges.total()));
    for (size_t v = 0; v < variants.size(); ++v) {
      variants[v].wall_ms.push_back(rdpn::bench::median(wall[v]));
      variants[v].cpu_ms.push_back(rdpn::bench::median(cpu[v]));
      variants[v].rmse.push_back(rmse(images[v], reference));
      double share = 0;
      variants[v].edge_rmse.push_back(masked_rmse(images[v], reference, edges, share));
      variants[v].edge_share.push_back(share);
      std::printf("  %s %.1f ms rmse %.3f", variants[v].name.c_str(), variants[v].wall_ms.back(),
                  variants[v].rmse.back());
    }
    std::printf("\n");
    if (frame == 0 && !out_dir.empty()) {
      fs::create_directories(out_dir);
      write_side_by_side(out_dir / "pbr_noise_scene0.png", reference, images);
    }
  }
  auto mean = [](const std::vector<double>& values) {
    double sum = 0;
    for (double value : values) sum += value;
    return sum / static_cast<double>(values.size());
  };
  std::printf("\n%-14s %5s %9s %9s %8s %10s %9s %10s %10s %8s\n", "variant", "spp", "adaptive",
              "wall ms", "CPU ms", "RMSE (8b)", "time/1st", "RMSE/1st", "edge RMSE", "edge sq");
  const Variant& first = variants.front();
  for (const Variant& v : variants) {
    std::printf("%-14s %5d %9.4f %9.1f %8.1f %10.3f %9.3f %10.3f %10.3f %7.0f%%\n", v.name.c_str(),
                v.options.samples_per_pixel, v.options.adaptive_threshold, mean(v.wall_ms),
                mean(v.cpu_ms), mean(v.rmse), mean(v.wall_ms) / mean(first.wall_ms),
                mean(v.rmse) / mean(first.rmse), mean(v.edge_rmse), 100.0 * mean(v.edge_share));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "rdpn_bench_pbr_noise: %s\n", e.what());
  return 1;
}
