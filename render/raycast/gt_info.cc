#include "render/raycast/gt_info.h"

#include <algorithm>
#include <climits>

#include "render/util/error.h"

namespace rdpn {

std::array<int, 4> mask_bbox(const cv::Mat& mask, int x0, int y0) {
  RDPN_CHECK(mask.type() == CV_8U) << "mask type " << mask.type();
  int u_min = INT_MAX, v_min = INT_MAX, u_max = INT_MIN, v_max = INT_MIN;
  for (int v = 0; v < mask.rows; ++v) {
    const uint8_t* row = mask.ptr<uint8_t>(v);
    for (int u = 0; u < mask.cols; ++u) {
      if (!row[u]) continue;
      u_min = std::min(u_min, u);
      u_max = std::max(u_max, u);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
  }
  if (u_min == INT_MAX) return {-1, -1, -1, -1};
  return {u_min + x0, v_min + y0, u_max - u_min, v_max - v_min};
}

std::vector<cv::Mat> visible_masks(const LabelImage& labels, int instance_count) {
  std::vector<cv::Mat> masks;
  for (int i = 0; i < instance_count; ++i) {
    masks.push_back(cv::Mat::zeros(labels.height, labels.width, CV_8U));
  }
  for (int v = 0; v < labels.height; ++v) {
    for (int u = 0; u < labels.width; ++u) {
      const uint32_t id = labels.instance[static_cast<size_t>(v) * labels.width + u];
      if (id == 0) continue;
      RDPN_CHECK(static_cast<int>(id) <= instance_count) << "instance id " << id;
      masks[id - 1].at<uint8_t>(v, u) = 255;
    }
  }
  return masks;
}

std::vector<GtInfo> compute_gt_info(const std::vector<AmodalSilhouette>& amodal_silhouettes,
                                    const std::vector<cv::Mat>& visible,
                                    const std::vector<float>& depth_mm, int width, int height) {
  RDPN_CHECK(depth_mm.size() == static_cast<size_t>(width) * height) << "depth size";
  RDPN_CHECK(visible.size() == amodal_silhouettes.size()) << "visible masks";
  std::vector<GtInfo> infos(amodal_silhouettes.size());
  for (size_t i = 0; i < infos.size(); ++i) {
    const AmodalSilhouette& amodal = amodal_silhouettes[i];
    GtInfo& info = infos[i];
    info.px_count_all = amodal.px_count_all;
    info.px_count_visib = cv::countNonZero(visible[i]);
    // calc_gt_info.py: the silhouette's box only for an instance with visible pixels.
    if (info.px_count_visib > 0) info.bbox_obj = amodal.bbox_obj;
    info.bbox_visib = mask_bbox(visible[i]);
    int valid = 0;
    for (int v = 0; v < height; ++v) {
      const uint8_t* row = amodal.mask.ptr<uint8_t>(v);
      for (int u = 0; u < width; ++u) {
        if (row[u] && depth_mm[static_cast<size_t>(v) * width + u] > 0) ++valid;
      }
    }
    info.px_count_valid = valid;
    info.visib_fract =
        info.px_count_all > 0 ? static_cast<double>(info.px_count_visib) / info.px_count_all : 0.0;
  }
  return infos;
}

std::vector<GtInfo> compute_gt_info(const RenderedFrame& frame,
                                    const std::vector<float>& depth_mm) {
  const LabelImage& labels = frame.labels;
  const std::vector<cv::Mat> visible = visible_masks(labels, static_cast<int>(frame.amodal.size()));
  return compute_gt_info(frame.amodal, visible, depth_mm, labels.width, labels.height);
}

}  // namespace rdpn
