#include "render/dataset/dataset_writer.h"

#include <tbb/parallel_for.h>

#include <functional>

#include "render/dataset/measured_depth.h"
#include "render/dataset/visibility_masks.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

fs::path final_scene_dir(const fs::path& split_dir, int scene_id) {
  return split_dir / zero_padded6(scene_id);
}

fs::path temporary_scene_dir(const fs::path& split_dir, int scene_id) {
  return split_dir / (".tmp-" + zero_padded6(scene_id));
}

}  // namespace

void set_bop_visibility(const LabelRenderer& renderer, const std::vector<ExtraInstance>& extras,
                        PixelConvention pixels, FrameRecord& frame) {
  const Intrinsics& K = frame.camera.intrinsics;
  std::vector<float> clean;
  depth_as_read_back(frame.rendered.labels.depth_mm, frame.camera.depth_scale, clean);
  RenderedFrame sampled;
  const RenderedFrame& bop =
      bop_label_pass(renderer, K, frame.gt, extras, pixels, frame.rendered, sampled);
  frame.visible = bop19_visible_masks(renderer, K, frame.gt, bop, clean, kBop19DeltaMm, pixels);
  frame.bop_amodal.clear();  // empty: the rendered pass's silhouettes are BOP's
  if (&bop == &sampled) frame.bop_amodal = std::move(sampled.amodal);
}

fs::path scene_lock_file(const fs::path& split_dir, int scene_id) {
  return split_dir / (".lock-" + zero_padded6(scene_id));
}

bool scene_is_complete(const fs::path& split_dir, int scene_id) {
  return fs::is_directory(final_scene_dir(split_dir, scene_id));
}

std::vector<GtInfo> write_frame_files(const ScenePaths& paths, const FrameRecord& frame,
                                      const SceneWriterOptions& options) {
  const LabelImage& labels = frame.rendered.labels;
  const std::vector<float>& depth = frame.depth_mm.empty() ? labels.depth_mm : frame.depth_mm;
  const std::string where = paths.depth(frame.im_id).string();
  const int count = static_cast<int>(frame.gt.size());
  const std::vector<AmodalSilhouette>& amodal =
      frame.bop_amodal.empty() ? frame.rendered.amodal : frame.bop_amodal;
  RDPN_CHECK(static_cast<int>(amodal.size()) == count) << "amodal masks missing";
  RDPN_CHECK(static_cast<int>(frame.visible.size()) == count) << "visible masks missing";
  cv::Mat depth_png;
  if (options.write_depth) {
    depth_png = depth_to_png16(depth, labels.width, labels.height, frame.camera.depth_scale, where);
  }
  // Every file is independent of the others: encoded and written in parallel (the scene folder
  // is renamed into place only when complete, so the order does not matter).
  std::vector<std::function<void()>> writes;
  if (!frame.rgb.empty())
    writes.emplace_back([&] { write_image(paths.rgb(frame.im_id), frame.rgb); });
  if (options.write_depth) {
    writes.emplace_back([&] { write_image(paths.depth(frame.im_id), depth_png); });
  }
  if (options.write_labels) {
    writes.emplace_back([&] {
      // Versions 3 and 4 keep the depth inside the label pass's own silhouettes (its pixel
      // centres); version 4 predicts the object coordinates with the camera and the poses.
      std::vector<uint8_t> depth_region;
      if (stores_silhouette_depth(options.label_format)) {
        RDPN_CHECK(static_cast<int>(frame.rendered.amodal.size()) == count)
            << "the label pass's amodal silhouettes are missing";
        silhouette_union(frame.rendered.amodal, labels.width, labels.height, depth_region);
      }
      write_label_exr(paths.labels(frame.im_id), labels, {}, options.label_format,
                      options.label_compression, depth_region,
                      label_geometry(frame.camera.intrinsics, frame.gt));
    });
  }
  for (int gt_id = 0; gt_id < count; ++gt_id) {
    writes.emplace_back([&, gt_id] {
      write_image(paths.mask(frame.im_id, gt_id), amodal[gt_id].mask);
      write_image(paths.mask_visib(frame.im_id, gt_id), frame.visible[gt_id]);
    });
  }
  tbb::parallel_for(size_t{0}, writes.size(), [&](size_t i) { writes[i](); });
  return frame_gt_info(amodal, labels.width, labels.height, frame.visible, depth);
}

SceneWriter::SceneWriter(const fs::path& split_dir, int scene_id, const SceneWriterOptions& options)
    : split_dir_(split_dir), scene_id_(scene_id), options_(options) {
  temporary_.dir = temporary_scene_dir(split_dir, scene_id);
  ensure_writable_directory(split_dir);
  std::error_code ignored;
  fs::remove_all(temporary_.dir, ignored);
  for (const char* sub : {"rgb", "depth", "mask", "mask_visib", "labels"}) {
    ensure_writable_directory(temporary_.dir / sub);
  }
}

SceneWriter::~SceneWriter() {
  if (finished_) return;
  std::error_code ignored;
  fs::remove_all(temporary_.dir, ignored);
}

void SceneWriter::add_frame(const FrameRecord& frame) {
  RDPN_CHECK(!finished_) << "scene already finished";
  gt_info_[frame.im_id] = write_frame_files(temporary_, frame, options_);
  gt_[frame.im_id] = frame.gt;
  cameras_[frame.im_id] = frame.camera;
}

fs::path SceneWriter::finish() {
  RDPN_CHECK(!finished_) << "scene already finished";
  write_scene_gt(temporary_.scene_gt(), gt_);
  write_scene_camera(temporary_.scene_camera(), cameras_);
  write_scene_gt_info(temporary_.scene_gt_info(), gt_info_);
  for (const char* sub : {"rgb", "depth", "labels"}) {
    // Leave out folders a split does not use (e.g. no rgb/ for label-only runs).
    std::error_code ignored;
    if (fs::is_empty(temporary_.dir / sub, ignored)) fs::remove(temporary_.dir / sub, ignored);
  }
  const fs::path target = final_scene_dir(split_dir_, scene_id_);
  std::error_code error;
  fs::remove_all(target, error);
  fs::rename(temporary_.dir, target, error);
  if (error)
    throw_input_error(target.string(), "", "a scene folder that can be created", error.message());
  finished_ = true;
  return target;
}

}  // namespace rdpn
