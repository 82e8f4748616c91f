// Benchmark of `rdpn-render labels` (render/dataset/dataset_labels.h) on the 8 LM-O models at 640 x
// 480: the 100 real frames of LM-O test scene 2 (../shared/data/lmo/conformance: GT poses and
// cameras) copied into a temporary BOP split and labelled with every output written (mask/,
// mask_visib/, labels/, scene_gt_info.json). Prints
//   - images per second of whole runs (DatasetLabeler, `threads` worker threads), median over
//     rounds: without depth (instance-id partition), and with depth PNGs made from the rendered
//     depth plus a 1 mm step pattern (so that the bop19 rule applies and the PNGs are decoded);
//     and the same without the run's one-off BVH build (a LabelRenderer built alone just after,
//     its wall time subtracted): the rate of runs over many more than these 100 images;
//   - CPU milliseconds per image of each part on one thread (thread CPU time, so that other load
//     on the machine counts less; the label pass with new buffers per frame, render, and into
//     reused ones, render_into, as the run does it), with the encoders used before for comparison:
//     OpenEXR's own ZIP writer (default level 4, and level 1) and OpenCV's PNG encoder.
//   rdpn_bench_labels_dataset [LMO_DIR=../shared/data/lmo] [threads=2] [rounds=3]
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "render/dataset/dataset_labels.h"
#include "render/io/bop_io.h"
#include "render/io/codec/png_gray.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"

namespace fs = std::filesystem;

namespace {

double thread_cpu_ms() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return now.tv_sec * 1e3 + now.tv_nsec * 1e-6;
}

double load_average() {
  double load = 0;
  return getloadavg(&load, 1) == 1 ? load : -1;
}

double process_cpu_ms() {
  timespec now{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return now.tv_sec * 1e3 + now.tv_nsec * 1e-6;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

/// OpenEXR's own writer for the same channels (what write_label_exr used before).
void write_exr_openexr(const fs::path& file, const rdpn::LabelImage& labels, int zip_level) {
  const char* names[] = {"instance", "depth",      "obj.X",      "obj.Y",     "obj.Z",
                         "region",   "residual.X", "residual.Y", "residual.Z"};
  const std::vector<const void*> data = {
      labels.instance.data(), labels.depth_mm.data(), labels.obj_x.data(),
      labels.obj_y.data(),    labels.obj_z.data(),    labels.region.data(),
      labels.res_x.data(),    labels.res_y.data(),    labels.res_z.data()};
  Imf::Header header(labels.width, labels.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.zipCompressionLevel() = zip_level;
  Imf::FrameBuffer buffer;
  for (int i = 0; i < 9; ++i) {
    const Imf::PixelType type = (i == 0 || i == 5) ? Imf::UINT : Imf::FLOAT;
    header.channels().insert(names[i], Imf::Channel(type));
    buffer.insert(names[i], Imf::Slice(type, static_cast<char*>(const_cast<void*>(data[i])), 4,
                                       4 * static_cast<size_t>(labels.width)));
  }
  Imf::OutputFile out(file.c_str(), header);
  out.setFrameBuffer(buffer);
  out.writePixels(labels.height);
}

/// DATASET/camera.json, DATASET/test/000002/{scene_gt,scene_camera}.json from the conformance
/// frames; models are read from LMO_DIR/models.
void make_split(const fs::path& lmo, const fs::path& dataset) {
  fs::remove_all(dataset);
  const fs::path scene = dataset / "test" / "000002";
  fs::create_directories(scene);
  fs::copy_file(lmo / "conformance" / "camera.json", dataset / "camera.json");
  for (const char* name : {"scene_gt.json", "scene_camera.json"}) {
    fs::copy_file(lmo / "conformance" / "test" / "000002" / name, scene / name);
  }
}

void remove_outputs(const fs::path& scene) {
  for (const char* sub : {"mask", "mask_visib", "labels"}) fs::remove_all(scene / sub);
  fs::remove(scene / "scene_gt_info.json");
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path lmo = argc > 1 ? fs::path(argv[1]) : fs::path("../shared/data/lmo");
  const int threads = argc > 2 ? std::stoi(argv[2]) : 2;
  const int rounds = argc > 3 ? std::stoi(argv[3]) : 3;
  if (!fs::exists(lmo / "models" / "models_info.json") ||
      !fs::exists(lmo / "conformance" / "test" / "000002" / "scene_gt.json")) {
    std::fprintf(stderr, "labels_bench: no LM-O models or conformance frames under %s\n",
                 lmo.c_str());
    return 2;
  }
  const fs::path work =
      fs::temp_directory_path() / ("rdpn-labels-bench-" + std::to_string(::getpid()));
  const fs::path dataset = work / "lmo";
  const fs::path scene = dataset / "test" / "000002";
  make_split(lmo, dataset);

  rdpn::LabelsDatasetOptions options;
  options.dataset_dir = dataset;
  options.split = "test";
  options.models_dir = lmo / "models";

  // --- parts, one thread --------------------------------------------------------------------
  std::vector<std::pair<std::string, double>> parts;  // name, CPU ms per image
  int images = 0, instances = 0;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const rdpn::ObjectDb db = rdpn::ObjectDb::load(lmo / "models", 32);
    const rdpn::LabelRenderer renderer(db);
    const rdpn::SceneGt gt = rdpn::read_scene_gt(scene / "scene_gt.json");
    const rdpn::SceneCamera cameras =
        rdpn::read_scene_camera(scene / "scene_camera.json", 640, 480);
    const fs::path out = work / "parts";
    fs::create_directories(out);
    double render = 0, render_into = 0, masks = 0, info = 0, png = 0, png_cv = 0, exr = 0,
           exr_plain = 0, exr_small = 0, exr_zip4 = 0, exr_zip1 = 0, bop19 = 0, exr_v3 = 0;
    size_t exr_v3_bytes = 0;
    size_t png_bytes = 0, png_cv_bytes = 0, exr_bytes = 0, exr_plain_bytes = 0, exr_small_bytes = 0,
           exr_zip4_bytes = 0;
    rdpn::RenderedFrame reused;         // render_into's buffers, as DatasetLabeler reuses them
    std::vector<uint8_t> depth_region;  // label version 3's
    for (const auto& [im_id, frame_gt] : gt) {
      const rdpn::Intrinsics& camera = cameras.at(im_id).intrinsics;
      double t = thread_cpu_ms();
      const rdpn::RenderedFrame frame = renderer.render(camera, frame_gt);
      render += thread_cpu_ms() - t;
      t = thread_cpu_ms();
      renderer.render_into(camera, frame_gt, {}, {}, reused);
      render_into += thread_cpu_ms() - t;
      t = thread_cpu_ms();
      const std::vector<cv::Mat> visible =
          rdpn::partition_masks(frame.labels, static_cast<int>(frame_gt.size()));
      masks += thread_cpu_ms() - t;
      t = thread_cpu_ms();
      const std::vector<rdpn::GtInfo> gt_info =
          rdpn::frame_gt_info(frame, visible, frame.labels.depth_mm);
      info += thread_cpu_ms() - t;
      // bop19 against a measured depth 1 mm behind the rendered one (every pixel measured).
      std::vector<float> measured = frame.labels.depth_mm;
      for (float& z : measured) z = z > 0 ? z + 1.0f : 0.0f;
      t = thread_cpu_ms();
      rdpn::bop19_visible_masks(renderer, camera, frame_gt, frame, measured, 15.0);
      bop19 += thread_cpu_ms() - t;
      for (size_t i = 0; i < frame_gt.size(); ++i) {
        for (const cv::Mat* mask : {&frame.amodal[i].mask, &visible[i]}) {
          const fs::path file = out / "mask.png";
          t = thread_cpu_ms();
          rdpn::write_image(file, *mask);
          png += thread_cpu_ms() - t;
          png_bytes += fs::file_size(file);
          std::vector<uchar> bytes;
          t = thread_cpu_ms();
          cv::imencode(".png", *mask, bytes);
          png_cv += thread_cpu_ms() - t;
          png_cv_bytes += bytes.size();
        }
      }
      t = thread_cpu_ms();
      // As the run does: version 4 with the silhouettes' union as its depth region.
      rdpn::silhouette_union(frame.amodal, frame.labels.width, frame.labels.height, depth_region);
      rdpn::write_label_exr(out / "labels.exr", frame.labels, frame.extent,
                            rdpn::kDefaultLabelFormat, rdpn::LabelCompression::kFast, depth_region,
                            rdpn::label_geometry(camera, frame_gt));
      exr += thread_cpu_ms() - t;
      exr_bytes += fs::file_size(out / "labels.exr");
      t = thread_cpu_ms();
      rdpn::silhouette_union(frame.amodal, frame.labels.width, frame.labels.height, depth_region);
      rdpn::write_label_exr(out / "v3.exr", frame.labels, frame.extent,
                            rdpn::LabelFormat::kCompactSilhouetteDepth,
                            rdpn::LabelCompression::kFast, depth_region);
      exr_v3 += thread_cpu_ms() - t;
      exr_v3_bytes += fs::file_size(out / "v3.exr");
      t = thread_cpu_ms();
      rdpn::write_label_exr(out / "plain.exr", frame.labels, frame.extent,
                            rdpn::LabelFormat::kPlain);
      exr_plain += thread_cpu_ms() - t;
      exr_plain_bytes += fs::file_size(out / "plain.exr");
      t = thread_cpu_ms();
      rdpn::write_label_exr(out / "small.exr", frame.labels, frame.extent,
                            rdpn::kDefaultLabelFormat, rdpn::LabelCompression::kSmall, depth_region,
                            rdpn::label_geometry(camera, frame_gt));
      exr_small += thread_cpu_ms() - t;
      exr_small_bytes += fs::file_size(out / "small.exr");
      t = thread_cpu_ms();
      write_exr_openexr(out / "openexr.exr", frame.labels, 4);
      exr_zip4 += thread_cpu_ms() - t;
      exr_zip4_bytes += fs::file_size(out / "openexr.exr");
      t = thread_cpu_ms();
      write_exr_openexr(out / "openexr.exr", frame.labels, 1);
      exr_zip1 += thread_cpu_ms() - t;
      ++images;
      instances += static_cast<int>(frame_gt.size());
    }
    const double n = images;
    parts = {
        {"label pass + amodal silhouettes", render / n},
        {"  the same into reused buffers (render_into)", render_into / n},
        {"mask_visib (partition)", masks / n},
        {"scene_gt_info entries", info / n},
        {"mask_visib (bop19, hidden parts traced)", bop19 / n},
        {"mask PNGs, encode + write (" + std::to_string(2 * instances / images) + ")", png / n},
        {"  before: OpenCV PNG encode only", png_cv / n},
        {"label EXR (version 4, the default), depth region + encode + write", exr / n},
        {"  label EXR version 4, --label-compression small", exr_small / n},
        {"  before: label EXR version 3", exr_v3 / n},
        {"  label EXR version 1 (plain), encode + write", exr_plain / n},
        {"  before: OpenEXR ZIP (level 4) + write", exr_zip4 / n},
        {"  OpenEXR ZIP level 1 + write", exr_zip1 / n}};
    std::printf("labels benchmark: %d LM-O frames (scene 2, %d instances), 640 x 480\n", images,
                instances);
    std::printf(
        "sizes per image: label EXR %.0f KB (small: %.0f KB; version 3: %.0f KB; version 1: %.0f "
        "KB; version 1 by OpenEXR's ZIP level 4: %.0f KB), mask PNG %.0f B (OpenCV: %.0f B)\n",
        exr_bytes / 1024.0 / n, exr_small_bytes / 1024.0 / n, exr_v3_bytes / 1024.0 / n,
        exr_plain_bytes / 1024.0 / n, exr_zip4_bytes / 1024.0 / n,
        static_cast<double>(png_bytes) / (2 * instances),
        static_cast<double>(png_cv_bytes) / (2 * instances));
  }
  std::printf("\nparts, one thread, CPU ms per image:\n");
  for (const auto& [name, ms] : parts) std::printf("  %-44s %8.2f\n", name.c_str(), ms);

  // --- whole runs -----------------------------------------------------------------------------
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  // The run builds its LabelRenderer (one Embree BVH per model, a fixed cost whatever the number
  // of images): timed alone here, so that the steady rate of long runs can be shown beside it.
  const rdpn::ObjectDb bvh_db = rdpn::ObjectDb::load(lmo / "models", 32);
  auto time_runs = [&](bool with_depth) {
    std::vector<double> rates, rates_total, cpu_ms, rates_steady, build_ms;
    int64_t bop19 = 0;
    for (int round = 0; round < rounds; ++round) {
      remove_outputs(scene);
      const auto start = std::chrono::steady_clock::now();
      rdpn::DatasetLabeler labeler(options);  // reads the split and the models
      const auto ready = std::chrono::steady_clock::now();
      const double cpu_start = process_cpu_ms();
      const rdpn::LabelsRunSummary summary = labeler.run();
      const double cpu = process_cpu_ms() - cpu_start;
      const auto done = std::chrono::steady_clock::now();
      const auto build_start = std::chrono::steady_clock::now();  // after the run: no effect on it
      { const rdpn::LabelRenderer renderer(bvh_db); }
      const double build_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
      const double n = static_cast<double>(summary.images_written);
      rates.push_back(n / std::chrono::duration<double>(done - ready).count());
      rates_total.push_back(n / std::chrono::duration<double>(done - start).count());
      cpu_ms.push_back(cpu / n);
      build_ms.push_back(1000 * build_s);
      rates_steady.push_back(n / (std::chrono::duration<double>(done - ready).count() - build_s));
      bop19 = summary.images_bop19;
    }
    std::printf(
        "  %-16s %6.1f images/s (%5.1f with loading the models), %5.1f CPU ms/image "
        "(%3lld bop19)\n",
        with_depth ? "with depth PNGs" : "without depth", median(rates), median(rates_total),
        median(cpu_ms), static_cast<long long>(bop19));
    std::printf("  %-16s %6.1f images/s without the run's one-off BVH build (%.0f ms wall)\n", "",
                median(rates_steady), median(build_ms));
  };
  std::printf("\nwhole runs, %d threads, median of %d rounds (load average %.1f):\n", threads,
              rounds, load_average());
  time_runs(false);
  {
    // Depth PNGs: the rendered depth + 1 mm on every other 8-pixel column (measured-like).
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, threads);
    const rdpn::ObjectDb db = rdpn::ObjectDb::load(lmo / "models", 32);
    const rdpn::LabelRenderer renderer(db);
    const rdpn::SceneGt gt = rdpn::read_scene_gt(scene / "scene_gt.json");
    const rdpn::SceneCamera cameras =
        rdpn::read_scene_camera(scene / "scene_camera.json", 640, 480);
    fs::create_directories(scene / "depth");
    for (const auto& [im_id, frame_gt] : gt) {
      const rdpn::ImageCamera& camera = cameras.at(im_id);
      rdpn::LabelPassOptions no_amodal;
      no_amodal.amodal = false;
      std::vector<float> depth =
          renderer.render(camera.intrinsics, frame_gt, no_amodal).labels.depth_mm;
      for (size_t i = 0; i < depth.size(); ++i) {
        if (depth[i] > 0 && (i / 8) % 2) depth[i] += 1.0f;
      }
      rdpn::ScenePaths paths{scene};
      rdpn::write_image(paths.depth(im_id),
                        rdpn::depth_to_png16(depth, 640, 480, camera.depth_scale, "bench"));
    }
    // Reading them, one thread: as the run does (png_gray.h), and OpenCV's decoder before.
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    std::vector<float> measured;
    rdpn::GrayPng png;
    double read = 0, read_cv = 0;
    for (const auto& [im_id, frame_gt] : gt) {
      const fs::path file = rdpn::ScenePaths{scene}.depth(im_id);
      const double scale = cameras.at(im_id).depth_scale;
      double t = thread_cpu_ms();
      rdpn::read_measured_depth(file, scale, 640, 480, measured, png);
      read += thread_cpu_ms() - t;
      t = thread_cpu_ms();
      const cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
      for (int v = 0; v < image.rows; ++v) {
        for (int u = 0; u < image.cols; ++u) {
          measured[static_cast<size_t>(v) * 640 + u] =
              static_cast<float>(image.at<uint16_t>(v, u)) * static_cast<float>(scale);
        }
      }
      read_cv += thread_cpu_ms() - t;
    }
    std::printf(
        "  depth PNG -> mm, one thread: %.2f CPU ms/image (OpenCV imread + convert: %.2f)\n",
        read / gt.size(), read_cv / gt.size());
  }
  time_runs(true);
  fs::remove_all(work);
  return 0;
}
