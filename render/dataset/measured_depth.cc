// Reading measured depth (measured_depth.h): 16-bit PNGs through png_gray.h's decoder, anything
// else OpenCV reads as uint16 through image_io.h.
#include "render/dataset/measured_depth.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "render/io/codec/png_gray.h"
#include "render/io/image_io.h"
#include "render/util/atomic_file.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

/// Throws rdpn::Error naming `file` unless a depth image of cols x rows is width x height.
void check_depth_size(const fs::path& file, int cols, int rows, int width, int height) {
  if (cols == width && rows == height) return;
  throw_input_error(
      file.string(), "size",
      std::to_string(width) + " x " + std::to_string(height) + " (the scene's images)",
      std::to_string(cols) + " x " + std::to_string(rows));
}

/// out[u] = float32(value u) * scale for the `width` big-endian uint16 values of `row` (a PNG
/// row), as bop_toolkit converts a depth PNG to mm.
void big_endian_to_mm(const uint8_t* row, int width, float scale, float* out) {
  for (int u = 0; u < width; ++u) {
    const int value = (row[2 * u] << 8) | row[2 * u + 1];
    out[u] = static_cast<float>(value) * scale;
  }
}

}  // namespace

std::vector<float> read_measured_depth(const fs::path& file, double depth_scale, int width,
                                       int height) {
  std::vector<float> depth;
  GrayPng png;
  read_measured_depth(file, depth_scale, width, height, depth, png);
  return depth;
}

void read_measured_depth(const fs::path& file, double depth_scale, int width, int height,
                         std::vector<float>& depth_mm, GrayPng& png) {
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) {
    throw_input_error(file.string(), "depth_scale", "a positive number",
                      std::to_string(depth_scale));
  }
  // bop_toolkit: inout.load_depth gives float32, then depth *= depth_scale in float32.
  const float scale = static_cast<float>(depth_scale);
  const std::string bytes = read_file(file);
  if (decode_gray_png(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), png) &&
      png.bit_depth == 16) {
    check_depth_size(file, png.width, png.height, width, height);
    depth_mm.resize(static_cast<size_t>(width) * height);
    for (int v = 0; v < height; ++v) {
      big_endian_to_mm(png.row(v), width, scale, depth_mm.data() + static_cast<size_t>(v) * width);
    }
    return;
  }
  const cv::Mat image = decode_image(file, bytes);  // not a 16-bit grayscale PNG it takes
  if (image.type() != CV_16UC1) {
    throw_input_error(file.string(), "", "a single-channel uint16 depth PNG (BOP)",
                      std::to_string(image.channels()) + " channel(s) of OpenCV depth " +
                          std::to_string(image.depth()));
  }
  check_depth_size(file, image.cols, image.rows, width, height);
  depth_mm.resize(static_cast<size_t>(width) * height);
  for (int v = 0; v < height; ++v) {
    const uint16_t* row = image.ptr<uint16_t>(v);
    float* out = depth_mm.data() + static_cast<size_t>(v) * width;
    for (int u = 0; u < width; ++u) out[u] = static_cast<float>(row[u]) * scale;
  }
}

void depth_as_read_back(const std::vector<float>& depth_mm, double depth_scale,
                        std::vector<float>& out) {
  RDPN_CHECK(depth_scale > 0 && std::isfinite(depth_scale)) << "depth_scale " << depth_scale;
  const float scale = static_cast<float>(depth_scale);
  const double max_value = 65535.0;
  out.resize(depth_mm.size());
  for (size_t i = 0; i < depth_mm.size(); ++i) {
    // Background (most pixels): the 0 (of its sign) that the division and round below give.
    if (depth_mm[i] == 0.0f) {
      out[i] = depth_mm[i];
      continue;
    }
    // depth_to_png16's value (round half away from zero), then the reader's float32 product.
    const double value = std::round(static_cast<double>(depth_mm[i]) / depth_scale);
    out[i] = static_cast<float>(std::clamp(value, 0.0, max_value)) * scale;
  }
}

}  // namespace rdpn
