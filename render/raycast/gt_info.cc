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

std::vector<GtInfo> compute_gt_info(const RenderedFrame& frame,
                                    const std::vector<float>& depth_mm) {
  const LabelImage& labels = frame.labels;
  RDPN_CHECK(depth_mm.size() == labels.pixel_count()) << "depth size";
  const int count = static_cast<int>(frame.amodal.size());
  const std::vector<cv::Mat> visible = visible_masks(labels, count);
  std::vector<GtInfo> infos(count);
  for (int i = 0; i < count; ++i) {
    const AmodalSilhouette& amodal = frame.amodal[i];
    GtInfo& info = infos[i];
    info.px_count_all = amodal.px_count_all;
    info.bbox_obj = amodal.bbox_obj;
    info.px_count_visib = cv::countNonZero(visible[i]);
    info.bbox_visib = mask_bbox(visible[i]);
    int valid = 0;
    for (int v = 0; v < labels.height; ++v) {
      const uint8_t* row = amodal.mask.ptr<uint8_t>(v);
      for (int u = 0; u < labels.width; ++u) {
        if (row[u] && depth_mm[static_cast<size_t>(v) * labels.width + u] > 0) ++valid;
      }
    }
    info.px_count_valid = valid;
    info.visib_fract =
        info.px_count_all > 0 ? static_cast<double>(info.px_count_visib) / info.px_count_all : 0.0;
  }
  return infos;
}

}  // namespace rdpn
