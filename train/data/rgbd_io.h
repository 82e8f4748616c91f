#pragma once
// The RGB-D image the estimators take (estimate/pose_estimator.h) and its reading: from a BOP
// split, or from loose files for `rdpn-train infer`. Every mismatch is an rdpn::Error naming the
// file, the field, what was expected and what was found.
#include <filesystem>
#include <utility>

#include <opencv2/core.hpp>

#include "render/geometry/camera.h"
#include "render/io/bop_io.h"

namespace rdpn::train {

/// One image as the estimators take it: colour (CV_8UC3, BGR), depth (CV_32F, mm, 0 = none)
/// and the pinhole camera (width and height = the images' size).
struct RgbdImage {
  cv::Mat bgr;
  cv::Mat depth_mm;
  Intrinsics k;
};

/// Colour (PNG or JPG, grey and 16-bit converted to 8-bit BGR) and depth (uint16 PNG times
/// depth_scale, mm) of one image; both must have the camera's size.
RgbdImage read_rgbd(const std::filesystem::path& rgb, const std::filesystem::path& depth,
                    const Intrinsics& k, double depth_scale);

/// Image im_id of a BOP scene (rgb/{im}.png or .jpg, depth/{im}.png), camera from scene_camera.
RgbdImage read_bop_rgbd(const ScenePaths& scene, int im_id, const ImageCamera& camera);

/// Width and height of a split's images: DATASET/camera.json where it exists, else the first RGB
/// image (PNG or JPG) of `first_scene`, whose ground truth is `gt`.
std::pair<int, int> split_image_size(const std::filesystem::path& split_dir,
                                     const ScenePaths& first_scene, const SceneGt& gt);

/// Throws rdpn::Error naming `depth_file` when the depth does not look like millimetres: the
/// median of the valid depths must lie in [min_mm, max_mm] (default 50 mm .. 20 m). A depth
/// stored in metres or in 0.1 mm steps with depth_scale 1 fails this, with a hint at
/// --depth-scale.
void check_depth_is_mm(const cv::Mat& depth_mm, const std::filesystem::path& depth_file,
                       double depth_scale, double min_mm = 50, double max_mm = 20000);

}  // namespace rdpn::train
