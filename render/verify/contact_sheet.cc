#include "render/verify/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "render/io/bop_io.h"
#include "render/io/image_io.h"
#include "render/io/label_file.h"
#include "render/util/error.h"
#include "render/verify/palette.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

cv::Mat depth_tile(const cv::Mat& depth16) {
  std::vector<uint16_t> values;
  for (int v = 0; v < depth16.rows; ++v) {
    for (int u = 0; u < depth16.cols; ++u) {
      if (const uint16_t d = depth16.at<uint16_t>(v, u)) values.push_back(d);
    }
  }
  cv::Mat grey(depth16.size(), CV_8U, cv::Scalar(0));
  if (!values.empty()) {
    // Robust range: 2nd to 98th percentile; near is bright.
    std::sort(values.begin(), values.end());
    const double lo = values[values.size() * 2 / 100];
    const double hi = std::max(lo + 1, static_cast<double>(values[values.size() * 98 / 100]));
    for (int v = 0; v < depth16.rows; ++v) {
      for (int u = 0; u < depth16.cols; ++u) {
        const uint16_t d = depth16.at<uint16_t>(v, u);
        if (d == 0) continue;
        const double t = std::clamp((hi - d) / (hi - lo), 0.0, 1.0);
        grey.at<uint8_t>(v, u) = static_cast<uint8_t>(1 + std::lround(254 * t));
      }
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), grey == 0);
  return colour;
}

cv::Mat masks_tile(const cv::Mat& rgb, const ScenePaths& paths, int im_id, int count) {
  cv::Mat tile = rgb * 0.35;
  for (int gt_id = 0; gt_id < count; ++gt_id) {
    const cv::Mat mask = read_image(paths.mask_visib(im_id, gt_id));
    if (mask.size() != tile.size()) {
      throw_input_error(paths.mask_visib(im_id, gt_id).string(), "", "the image size", "another");
    }
    const cv::Vec3b colour = instance_colour(static_cast<int>(gt_id));
    for (int v = 0; v < tile.rows; ++v) {
      for (int u = 0; u < tile.cols; ++u) {
        if (mask.at<uint8_t>(v, u) == 0) continue;
        cv::Vec3b& pixel = tile.at<cv::Vec3b>(v, u);
        for (int c = 0; c < 3; ++c) pixel[c] = static_cast<uint8_t>((pixel[c] + 2 * colour[c]) / 3);
      }
    }
  }
  return tile;
}

cv::Mat region_tile(const fs::path& label_file, const cv::Size& size) {
  cv::Mat tile(size, CV_8UC3, cv::Scalar(40, 40, 40));
  if (!fs::exists(label_file)) return tile;
  const LabelImage labels = read_label_exr(label_file, size.width, size.height);
  tile.setTo(cv::Scalar(0, 0, 0));
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      const size_t i = static_cast<size_t>(v) * size.width + u;
      if (labels.region[i] == 0) continue;
      tile.at<cv::Vec3b>(v, u) = anchor_colour(static_cast<int>(labels.region[i]) - 1);
    }
  }
  return tile;
}

void caption(cv::Mat& tile, const std::string& text) {
  const cv::Point origin(4, 14);
  cv::putText(tile, text, origin, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 3,
              cv::LINE_AA);
  cv::putText(tile, text, origin, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
}

cv::Mat to_tile(const cv::Mat& image, int width, int interpolation) {
  const int height =
      std::max(1, static_cast<int>(std::lround(image.rows * double(width) / image.cols)));
  cv::Mat tile;
  cv::resize(image, tile, cv::Size(width, height), 0, 0, interpolation);
  return tile;
}

/// Throws rdpn::Error naming `file` unless `image` is of `size` (which `where` gave).
void check_image_size(const fs::path& file, const cv::Mat& image, const cv::Size& size,
                      const std::string& where) {
  if (image.size() == size) return;
  throw_input_error(
      file.string(), "size",
      std::to_string(size.width) + " x " + std::to_string(size.height) + " (" + where + ")",
      std::to_string(image.cols) + " x " + std::to_string(image.rows));
}

}  // namespace

cv::Mat make_contact_sheet(const ContactSheetOptions& options) {
  if (options.images < 1 || options.tile_width < 16) {
    throw_input_error("contact sheet", "images, tile width", ">= 1 image, >= 16 px",
                      std::to_string(options.images) + ", " + std::to_string(options.tile_width));
  }
  const fs::path split_dir = options.dataset_dir / options.split;
  if (!fs::is_directory(split_dir))
    throw_input_error(split_dir.string(), "", "a split folder", "missing");
  struct Frame {
    ScenePaths paths;
    int im_id;
    int instances;
  };
  std::vector<Frame> frames;
  for (int scene_id : list_scene_ids(split_dir)) {
    ScenePaths paths{split_dir / zero_padded6(scene_id)};
    for (const auto& [im_id, gt] : read_scene_gt(paths.scene_gt())) {
      frames.push_back({paths, im_id, static_cast<int>(gt.size())});
    }
  }
  if (frames.empty()) throw_input_error(split_dir.string(), "", "complete scenes", "none");
  std::optional<cv::Size> dataset_size;
  if (fs::exists(options.dataset_dir / "camera.json")) {
    const ImageCamera camera = read_camera_json(options.dataset_dir / "camera.json");
    dataset_size = cv::Size(camera.intrinsics.width, camera.intrinsics.height);
  }
  const int rows = std::min<int>(options.images, static_cast<int>(frames.size()));
  std::vector<cv::Mat> lines;
  for (int row = 0; row < rows; ++row) {
    const Frame& f = frames[static_cast<size_t>(row) * frames.size() / rows];
    cv::Mat rgb = read_image(f.paths.rgb(f.im_id));
    if (rgb.channels() == 1) cv::cvtColor(rgb, rgb, cv::COLOR_GRAY2BGR);
    const cv::Mat depth = read_image(f.paths.depth(f.im_id));
    if (depth.type() != CV_16U) {
      throw_input_error(f.paths.depth(f.im_id).string(), "", "a uint16 depth PNG",
                        std::to_string(depth.channels()) + " channel(s) of OpenCV depth " +
                            std::to_string(depth.depth()));
    }
    // The image size is the camera's (camera.json) where there is one, else the depth's.
    const cv::Size size = dataset_size ? *dataset_size : depth.size();
    const std::string where = dataset_size ? "camera.json" : "the depth image";
    check_image_size(f.paths.depth(f.im_id), depth, size, where);
    check_image_size(f.paths.rgb(f.im_id), rgb, size, where);
    const int w = options.tile_width;
    std::vector<cv::Mat> tiles = {
        to_tile(rgb, w, cv::INTER_AREA), to_tile(depth_tile(depth), w, cv::INTER_NEAREST),
        to_tile(masks_tile(rgb, f.paths, f.im_id, f.instances), w, cv::INTER_NEAREST),
        to_tile(region_tile(f.paths.labels(f.im_id), rgb.size()), w, cv::INTER_NEAREST)};
    caption(tiles[0], f.paths.dir.filename().string() + " / " + zero_padded6(f.im_id));
    if (row == 0) {
      caption(tiles[1], "depth");
      caption(tiles[2], "mask_visib");
      caption(tiles[3], "region");
    }
    cv::Mat line;
    cv::hconcat(tiles, line);
    lines.push_back(line);
  }
  cv::Mat sheet;
  cv::vconcat(lines, sheet);
  return sheet;
}

void write_contact_sheet(const fs::path& file, const ContactSheetOptions& options) {
  write_image(file, make_contact_sheet(options));
}

}  // namespace rdpn
