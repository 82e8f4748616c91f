#include "render/image_io.h"

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "render/atomic_file.h"
#include "render/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

std::string describe_mat(const cv::Mat& image) {
  std::ostringstream out;
  out << image.cols << " x " << image.rows << ", " << image.channels() << " channel(s) of ";
  switch (image.depth()) {
    case CV_8U:
      out << "uint8";
      break;
    case CV_16U:
      out << "uint16";
      break;
    case CV_32F:
      out << "float32";
      break;
    default:
      out << "OpenCV depth " << image.depth();
  }
  return out.str();
}

std::string format_depth(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

}  // namespace

cv::Mat depth_to_png16(const std::vector<float>& depth_mm, int width, int height,
                       double depth_scale, const std::string& where) {
  RDPN_CHECK(width >= 0 && height >= 0) << width << " x " << height;
  RDPN_CHECK(depth_mm.size() == static_cast<size_t>(width) * height)
      << depth_mm.size() << " depths for " << width << " x " << height;
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) {
    throw_input_error(where, "depth_scale", "a positive number", format_depth(depth_scale));
  }
  cv::Mat png(height, width, CV_16UC1);
  const double max_value = std::numeric_limits<uint16_t>::max();
  for (int v = 0; v < height; ++v) {
    uint16_t* row = png.ptr<uint16_t>(v);
    for (int u = 0; u < width; ++u) {
      const float depth = depth_mm[static_cast<size_t>(v) * width + u];
      // Round half away from zero (std::round), as the design asks.
      const double value = std::round(static_cast<double>(depth) / depth_scale);
      if (!(value >= 0 && value <= max_value)) {
        throw_input_error(where,
                          "depth at pixel (" + std::to_string(u) + ", " + std::to_string(v) + ")",
                          "0 to " + format_depth(max_value * depth_scale) +
                              " mm (uint16 at depth_scale " + format_depth(depth_scale) + ")",
                          format_depth(depth) + " mm");
      }
      row[u] = static_cast<uint16_t>(value);
    }
  }
  return png;
}

void write_image(const fs::path& file, const cv::Mat& image) {
  if (image.empty()) throw_input_error(file.string(), "", "a non-empty image", "an empty image");
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    throw_input_error(file.string(), "", "an 8-bit or 16-bit image", describe_mat(image));
  }
  const std::string ext = file.extension().string();
  if ((ext == ".jpg" || ext == ".jpeg") && image.depth() != CV_8U) {
    // OpenCV would silently convert to 8 bits; say so instead.
    throw_input_error(file.string(), "", "an 8-bit image for JPEG", describe_mat(image));
  }
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(ext, image, bytes)) {
      throw_input_error(file.string(), "", "an image OpenCV can encode as " + ext,
                        describe_mat(image));
    }
  } catch (const cv::Exception& error) {
    throw_input_error(file.string(), "", "an image format OpenCV can write (.png, .jpg)",
                      "\"" + ext + "\" for " + describe_mat(image) + " (" + error.what() + ")");
  }
  write_file_atomic(file,
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

cv::Mat read_image(const fs::path& file) {
  const std::string bytes = read_file(file);
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    if (!bytes.empty()) image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& error) {
    throw_input_error(file.string(), "", "an image OpenCV can decode", error.what());
  }
  if (image.empty()) {
    throw_input_error(file.string(), "", "an image OpenCV can decode",
                      std::to_string(bytes.size()) + " bytes it cannot decode");
  }
  return image;
}

std::vector<float> read_depth_mm(const fs::path& file, double depth_scale, int expected_width,
                                 int expected_height) {
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) {
    throw_input_error(file.string(), "depth_scale", "a positive number", format_depth(depth_scale));
  }
  const cv::Mat image = read_image(file);
  if (image.type() != CV_16UC1) {
    throw_input_error(file.string(), "", "a single-channel uint16 depth image",
                      describe_mat(image));
  }
  if (image.cols != expected_width || image.rows != expected_height) {
    throw_input_error(file.string(), "size",
                      std::to_string(expected_width) + " x " + std::to_string(expected_height),
                      std::to_string(image.cols) + " x " + std::to_string(image.rows));
  }
  std::vector<float> depth(static_cast<size_t>(image.cols) * image.rows);
  for (int v = 0; v < image.rows; ++v) {
    const uint16_t* row = image.ptr<uint16_t>(v);
    for (int u = 0; u < image.cols; ++u) {
      depth[static_cast<size_t>(v) * image.cols + u] =
          static_cast<float>(static_cast<double>(row[u]) * depth_scale);
    }
  }
  return depth;
}

}  // namespace rdpn
