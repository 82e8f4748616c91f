#pragma once
// Measured depth: a BOP split's depth PNGs read as bop_toolkit reads them (float32(value) *
// float32(depth_scale), millimetres, row-major width * height, 0 = no measurement), and the test
// whether such a depth is the label pass's own depth quantised (data `rdpn-render scenes` wrote;
// the labels job's VisibilityMode::kAuto, dataset_labels.h).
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

/// True when `measured_mm` is the label pass's depth quantised by a depth PNG of this scale:
/// |measured - rendered| <= depth_scale / 2 (plus float rounding) at every pixel, 0 exactly where
/// nothing was hit.
bool depth_is_rendered(const std::vector<float>& measured_mm, const std::vector<float>& rendered_mm,
                       double depth_scale);

}  // namespace rdpn
