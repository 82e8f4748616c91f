// The visibility rules (visibility_masks.h): bop19 masks (the instance traced alone where another
// hides it), partition masks, and scene_gt_info from a frame's masks in one pass per box.
#include "render/dataset/visibility_masks.h"

#include <algorithm>
#include <cstdint>

#include "render/io/image_io.h"
#include "render/raycast/visibility_row.h"
#include "render/util/error.h"

namespace rdpn {

PixelRect in_image_box(const AmodalSilhouette& amodal, int width, int height) {
  if (amodal.px_count_all == 0) return {};
  const auto& box = amodal.bbox_obj;
  PixelRect rect;
  rect.u0 = std::max(box[0], 0);
  rect.v0 = std::max(box[1], 0);
  rect.u1 = std::min(box[0] + box[2] + 1, width);
  rect.v1 = std::min(box[1] + box[3] + 1, height);
  return rect;
}

void silhouette_union(const std::vector<AmodalSilhouette>& amodal, int width, int height,
                      std::vector<uint8_t>& region) {
  region.assign(static_cast<size_t>(width) * height, 0);
  for (const AmodalSilhouette& silhouette : amodal) {
    RDPN_CHECK(silhouette.mask.rows == height && silhouette.mask.cols == width &&
               silhouette.mask.type() == CV_8U)
        << "amodal silhouette of " << silhouette.mask.cols << " x " << silhouette.mask.rows
        << ", not " << width << " x " << height;
    const PixelRect rect = in_image_box(silhouette, width, height);
    for (int v = rect.v0; v < rect.v1; ++v) {
      const uint8_t* inside = silhouette.mask.ptr<uint8_t>(v);
      uint8_t* out = region.data() + static_cast<size_t>(v) * width;
      for (int u = rect.u0; u < rect.u1; ++u) out[u] |= inside[u] != 0;
    }
  }
}

cv::Rect to_cv_rect(const PixelRect& rect) {
  return rect.empty() ? cv::Rect() : cv::Rect(rect.u0, rect.v0, rect.width(), rect.height());
}

/// Makes `masks` `count` zero CV_8U images of rows x cols: pixels held by one cv::Mat alone and
/// of that size are reused, and then only their `boxes` (where they may be non-zero; one per
/// mask, or none: anywhere) are cleared.
void clear_masks(std::vector<cv::Mat>& masks, const std::vector<cv::Rect>& boxes, size_t count,
                 int rows, int cols) {
  masks.resize(count);
  for (size_t i = 0; i < count; ++i) {
    cv::Mat& mask = masks[i];
    const bool reusable = mask.rows == rows && mask.cols == cols && mask.type() == CV_8U &&
                          mask.isContinuous() && mask.u != nullptr && mask.u->refcount == 1;
    if (!reusable || i >= boxes.size()) {
      zero_image(mask, rows, cols, CV_8U);
      continue;
    }
    const cv::Rect box = boxes[i] & cv::Rect(0, 0, cols, rows);
    if (!box.empty()) mask(box).setTo(0);
  }
}

/// partition_masks into `masks`: instance_count zero images of the labels' size; only the
/// pixels inside `extent` (when known) are read.
void partition_into_zeros(const LabelImage& labels, const LabelExtent& extent, int instance_count,
                          std::vector<cv::Mat>& masks) {
  const int width = labels.width;
  for (int v = 0; v < labels.height; ++v) {
    const int begin = extent.known() ? extent.begin[v] : 0;
    const int end = extent.known() ? extent.end[v] : width;
    const size_t row = static_cast<size_t>(v) * width;
    for (int u = begin; u < end; ++u) {
      const uint32_t id = labels.instance[row + u];
      if (id == 0) continue;
      RDPN_CHECK(static_cast<int>(id) <= instance_count) << "instance id " << id;
      masks[id - 1].data[row + u] = 255;
    }
  }
}

namespace {

/// hidden[(v - v0) * rect.width() + (u - u0)] = 1 (else 0) for the pixels of `rect` inside
/// instance `id`'s silhouette where the label pass saw another instance (or none); true if any.
bool mark_hidden(const AmodalSilhouette& amodal, const LabelImage& labels, uint32_t id,
                 const PixelRect& rect, std::vector<uint8_t>& hidden) {
  hidden.assign(static_cast<size_t>(rect.width()) * rect.height(), 0);
  int any = 0;
  for (int v = rect.v0; v < rect.v1; ++v) {
    const uint8_t* inside = amodal.mask.ptr<uint8_t>(v) + rect.u0;
    const uint32_t* visible_id =
        labels.instance.data() + static_cast<size_t>(v) * labels.width + rect.u0;
    uint8_t* out = hidden.data() + static_cast<size_t>(v - rect.v0) * rect.width();
    for (int k = 0; k < rect.width(); ++k) {  // branch-free: vectorised
      out[k] = (inside[k] != 0) & (visible_id[k] != id);
      any |= out[k];
    }
  }
  return any != 0;
}

}  // namespace

/// bop19_visible_masks into `masks`: one zero image of the labels' size per instance; only the
/// pixels inside each instance's silhouette box in the image are written.
void bop19_into_zeros(const LabelRenderer& renderer, const Intrinsics& camera,
                      const std::vector<GtInstance>& instances, const RenderedFrame& frame,
                      const std::vector<float>& measured_mm, double delta_mm,
                      std::vector<cv::Mat>& masks, PixelConvention convention) {
  const Intrinsics sampled = sampling_camera(camera, convention);
  const LabelImage& labels = frame.labels;
  const int width = labels.width, height = labels.height;
  RDPN_CHECK(measured_mm.size() == labels.pixel_count()) << "measured depth size";
  RDPN_CHECK(frame.amodal.size() == instances.size()) << "amodal silhouettes missing";
  RDPN_CHECK(masks.size() == instances.size()) << "masks";
  const std::vector<MeshInstance> meshes = renderer.mesh_instances(instances);
  const float delta = static_cast<float>(delta_mm);
  std::vector<uint8_t> hidden;  // per pixel of the box: traced alone
  std::vector<RayHit> alone;    // per pixel of the box: the instance alone (where hidden)
  std::vector<float> z_model;   // one row of the box: the model depth, mm
  for (size_t i = 0; i < instances.size(); ++i) {
    const AmodalSilhouette& amodal = frame.amodal[i];
    const PixelRect rect = in_image_box(amodal, width, height);
    if (rect.empty()) continue;
    // Silhouette pixels where another instance is in front: trace the instance alone there.
    const bool any_hidden = mark_hidden(amodal, labels, static_cast<uint32_t>(i) + 1, rect, hidden);
    if (any_hidden) {
      alone.resize(std::max(alone.size(), hidden.size()));  // trace writes every hidden pixel
      const FrameScene scene(renderer.caster(), meshes, static_cast<int>(i));
      scene.trace(sampled, rect, alone.data(), hidden.data());
    }
    z_model.resize(static_cast<size_t>(rect.width()));
    for (int v = rect.v0; v < rect.v1; ++v) {
      const size_t row = static_cast<size_t>(v) * width + static_cast<size_t>(rect.u0);
      const size_t local = static_cast<size_t>(v - rect.v0) * rect.width();
      std::copy_n(labels.depth_mm.data() + row, rect.width(), z_model.data());
      for (int k = 0; any_hidden && k < rect.width(); ++k) {
        if (hidden[local + k]) z_model[k] = alone[local + k].depth_mm;
      }
      bop19_visible_row(camera, rect.u0, v, rect.width(), amodal.mask.ptr<uint8_t>(v) + rect.u0,
                        z_model.data(), measured_mm.data() + row, delta,
                        masks[i].ptr<uint8_t>(v) + rect.u0);
    }
  }
}

std::vector<cv::Mat> partition_masks(const LabelImage& labels, int instance_count) {
  std::vector<cv::Mat> masks;
  partition_masks(labels, instance_count, masks);
  return masks;
}

void partition_masks(const LabelImage& labels, int instance_count, std::vector<cv::Mat>& masks) {
  clear_masks(masks, {}, static_cast<size_t>(std::max(instance_count, 0)), labels.height,
              labels.width);
  partition_into_zeros(labels, LabelExtent{}, instance_count, masks);
}

std::vector<cv::Mat> bop19_visible_masks(const LabelRenderer& renderer, const Intrinsics& camera,
                                         const std::vector<GtInstance>& instances,
                                         const RenderedFrame& frame,
                                         const std::vector<float>& measured_mm, double delta_mm,
                                         PixelConvention convention) {
  std::vector<cv::Mat> masks;
  bop19_visible_masks(renderer, camera, instances, frame, measured_mm, delta_mm, masks, convention);
  return masks;
}

void bop19_visible_masks(const LabelRenderer& renderer, const Intrinsics& camera,
                         const std::vector<GtInstance>& instances, const RenderedFrame& frame,
                         const std::vector<float>& measured_mm, double delta_mm,
                         std::vector<cv::Mat>& masks, PixelConvention convention) {
  clear_masks(masks, {}, instances.size(), frame.labels.height, frame.labels.width);
  bop19_into_zeros(renderer, camera, instances, frame, measured_mm, delta_mm, masks, convention);
}

std::vector<GtInfo> frame_gt_info(const RenderedFrame& frame, const std::vector<cv::Mat>& visible,
                                  const std::vector<float>& valid_depth_mm) {
  return frame_gt_info(frame.amodal, frame.labels.width, frame.labels.height, visible,
                       valid_depth_mm);
}

std::vector<GtInfo> frame_gt_info(const std::vector<AmodalSilhouette>& amodal_silhouettes,
                                  int width, int height, const std::vector<cv::Mat>& visible,
                                  const std::vector<float>& valid_depth_mm) {
  RDPN_CHECK(valid_depth_mm.size() == static_cast<size_t>(width) * height) << "depth size";
  RDPN_CHECK(visible.size() == amodal_silhouettes.size()) << "visible masks";
  std::vector<GtInfo> infos(amodal_silhouettes.size());
  for (size_t i = 0; i < infos.size(); ++i) {
    const AmodalSilhouette& amodal = amodal_silhouettes[i];
    GtInfo& info = infos[i];
    info.px_count_all = amodal.px_count_all;
    const PixelRect rect = in_image_box(amodal, width, height);
    int valid = 0, visib = 0;
    int u_min = width, v_min = height, u_max = -1, v_max = -1;
    for (int v = rect.v0; v < rect.v1; ++v) {
      const uint8_t* inside = amodal.mask.ptr<uint8_t>(v);
      const uint8_t* seen = visible[i].ptr<uint8_t>(v);
      const float* depth = valid_depth_mm.data() + static_cast<size_t>(v) * width;
      int row_visib = 0;
      for (int u = rect.u0; u < rect.u1; ++u) {  // branch-free: vectorised
        valid += (inside[u] != 0) & (depth[u] > 0);
        row_visib += seen[u] != 0;
      }
      if (row_visib == 0) continue;
      visib += row_visib;
      int first = rect.u0, last = rect.u1 - 1;
      while (!seen[first]) ++first;
      while (!seen[last]) --last;
      u_min = std::min(u_min, first);
      u_max = std::max(u_max, last);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    // Visible pixels lie inside the silhouette, so the box above saw all of them.
    RDPN_CHECK(visib == cv::countNonZero(visible[i])) << "visible pixels outside the silhouette";
    info.px_count_valid = valid;
    info.px_count_visib = visib;
    if (visib > 0) {  // calc_gt_info.py: both boxes only for an instance with visible pixels
      info.bbox_obj = amodal.bbox_obj;
      info.bbox_visib = {u_min, v_min, u_max - u_min, v_max - v_min};
    }
    info.visib_fract =
        info.px_count_all > 0 ? static_cast<double>(info.px_count_visib) / info.px_count_all : 0.0;
  }
  return infos;
}

const RenderedFrame& bop_label_pass(const LabelRenderer& renderer, const Intrinsics& camera,
                                    const std::vector<GtInstance>& instances,
                                    const std::vector<ExtraInstance>& extras,
                                    PixelConvention pixels, const RenderedFrame& opencv,
                                    RenderedFrame& storage) {
  if (pixels == PixelConvention::kOpenCv) return opencv;
  renderer.render_into(sampling_camera(camera, pixels), instances, {}, extras, storage);
  return storage;
}

}  // namespace rdpn
