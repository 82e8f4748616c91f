#include "train/data/rgbd_io.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "render/io/image_io.h"
#include "render/util/error.h"

namespace rdpn::train {
namespace fs = std::filesystem;

RgbdImage read_rgbd(const fs::path& rgb, const fs::path& depth, const Intrinsics& k,
                    double depth_scale) {
  RgbdImage image;
  image.k = k;
  image.bgr = read_image(rgb);
  if (image.bgr.channels() == 1) cv::cvtColor(image.bgr, image.bgr, cv::COLOR_GRAY2BGR);
  if (image.bgr.channels() == 4) cv::cvtColor(image.bgr, image.bgr, cv::COLOR_BGRA2BGR);
  if (image.bgr.depth() == CV_16U) image.bgr.convertTo(image.bgr, CV_8U, 1.0 / 257.0);
  if (image.bgr.cols != k.width || image.bgr.rows != k.height)
    throw_input_error(rgb.string(), "size",
                      std::to_string(k.width) + " x " + std::to_string(k.height) +
                          " (the camera's width x height)",
                      std::to_string(image.bgr.cols) + " x " + std::to_string(image.bgr.rows));
  if (!fs::exists(depth))
    throw_input_error(depth.string(), "", "a depth PNG (RDPN needs depth)", "no such file");
  std::vector<float> values = read_depth_mm(depth, depth_scale, k.width, k.height);
  image.depth_mm = cv::Mat(k.height, k.width, CV_32F, values.data()).clone();
  return image;
}

RgbdImage read_bop_rgbd(const ScenePaths& scene, int im_id, const ImageCamera& camera) {
  fs::path rgb = scene.rgb(im_id);
  if (!fs::exists(rgb)) rgb = scene.rgb(im_id, ".jpg");
  return read_rgbd(rgb, scene.depth(im_id), camera.intrinsics, camera.depth_scale);
}

std::pair<int, int> split_image_size(const fs::path& split_dir, const ScenePaths& first_scene,
                                     const SceneGt& gt) {
  const fs::path camera_json = split_dir.parent_path() / "camera.json";
  if (fs::exists(camera_json)) {
    const ImageCamera camera = read_camera_json(camera_json);
    return {camera.intrinsics.width, camera.intrinsics.height};
  }
  if (gt.empty()) throw_input_error(first_scene.scene_gt().string(), "", "images", "none");
  fs::path rgb = first_scene.rgb(gt.begin()->first);
  if (!fs::exists(rgb)) rgb = first_scene.rgb(gt.begin()->first, ".jpg");
  const cv::Mat image = read_image(rgb);
  return {image.cols, image.rows};
}

void check_depth_is_mm(const cv::Mat& depth_mm, const fs::path& depth_file, double depth_scale,
                       double min_mm, double max_mm) {
  std::vector<float> valid;
  for (int v = 0; v < depth_mm.rows; v += 4)
    for (int u = 0; u < depth_mm.cols; u += 4)
      if (depth_mm.at<float>(v, u) > 0) valid.push_back(depth_mm.at<float>(v, u));
  if (valid.empty())
    throw_input_error(depth_file.string(), "depth", "some valid (non-zero) depth", "none");
  auto mid = valid.begin() + valid.size() / 2;
  std::nth_element(valid.begin(), mid, valid.end());
  if (*mid >= min_mm && *mid <= max_mm) return;
  std::ostringstream expected, found;
  expected << "a median depth in [" << min_mm << ", " << max_mm << "] mm";
  found << *mid << " mm with depth_scale " << depth_scale
        << " (set --depth-scale so that value x depth_scale is millimetres)";
  throw_input_error(depth_file.string(), "depth_scale", expected.str(), found.str());
}

}  // namespace rdpn::train
