#pragma once
// Measured depth: a BOP split's depth PNGs read as bop_toolkit reads them (float32(value) *
// float32(depth_scale), millimetres, row-major width * height, 0 = no measurement), and a
// rendered depth as such a PNG would give it back (the depth the bop19 rule compares with).
#include <filesystem>
#include <vector>

namespace rdpn {

struct GrayPng;

/// Measured depth of a BOP depth PNG as bop_toolkit reads it: float32(value) * float32(scale), mm.
/// Throws rdpn::Error naming the file unless it is a single-channel uint16 image of this size.
std::vector<float> read_measured_depth(const std::filesystem::path& file, double depth_scale,
                                       int width, int height);

/// read_measured_depth into `depth_mm` (width * height values, row-major; its memory is reused),
/// with `png` as working memory kept between calls (png_gray.h's decoder takes BOP's PNGs).
void read_measured_depth(const std::filesystem::path& file, double depth_scale, int width,
                         int height, std::vector<float>& depth_mm, GrayPng& png);

/// `depth_mm` as it reads back (read_measured_depth) from the depth PNG that depth_to_png16
/// (image_io.h) writes at `depth_scale`: float32(round(depth / scale)) * float32(scale), mm; values
/// beyond the PNG's range are clamped to it (writing them is an error).
void depth_as_read_back(const std::vector<float>& depth_mm, double depth_scale,
                        std::vector<float>& out);

}  // namespace rdpn
