#pragma once
// BOP image files: uint16 depth PNGs and 8-bit mask PNGs, written atomically through
// atomic_file.h; colour images as PNG or JPG.
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace rdpn {

/// Encodes depth (mm, 0 = none) as uint16 value = round(depth_mm / depth_scale), rounding half
/// away from zero; throws rdpn::Error naming `where` and the pixel if a depth is negative, not
/// finite or does not fit in 16 bits at this scale.
cv::Mat depth_to_png16(const std::vector<float>& depth_mm, int width, int height,
                       double depth_scale, const std::string& where);

/// Makes `image` a zero-filled rows x cols image of `type`, reusing its pixels when it already
/// has that size and type and shares them with no other cv::Mat (else it gets new pixels).
void zero_image(cv::Mat& image, int rows, int cols, int type);

/// Writes any 8-bit or 16-bit image as PNG (or JPG by extension), atomically. PNGs of grey 8-bit
/// masks are runs-only deflate streams where that is small; grey 8-bit, BGR and grey 16-bit
/// images otherwise come from codec/png_deflate.h; other PNGs and JPGs from OpenCV.
void write_image(const std::filesystem::path& file, const cv::Mat& image);

/// write_image of a mask (8-bit, one channel, PNG) that is 0 outside `box` (the caller's
/// promise; `box` is clipped to the image): the same bytes, but the pixels outside `box` are not
/// read. Other images and file types are written by write_image.
void write_mask_png(const std::filesystem::path& file, const cv::Mat& mask, const cv::Rect& box);

/// Reads an image unchanged (IMREAD_UNCHANGED); throws rdpn::Error naming the file if missing
/// or undecodable. decode_image(file, read_file(file)).
cv::Mat read_image(const std::filesystem::path& file);

/// The image of a file's bytes as OpenCV's imdecode(IMREAD_UNCHANGED) gives it: grayscale 8- and
/// 16-bit PNGs through png_gray.h's decoder (the same pixels, faster), anything else through
/// OpenCV. Throws rdpn::Error naming `file` (where the bytes came from) if undecodable.
cv::Mat decode_image(const std::filesystem::path& file, const std::string& bytes);

/// Reads a BOP depth PNG into mm (value * depth_scale); throws rdpn::Error naming the file unless
/// it is single-channel uint16 of the expected size.
std::vector<float> read_depth_mm(const std::filesystem::path& file, double depth_scale,
                                 int expected_width, int expected_height);

}  // namespace rdpn
