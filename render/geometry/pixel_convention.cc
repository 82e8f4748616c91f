#include "render/geometry/pixel_convention.h"

#include "render/util/error.h"

namespace rdpn {

PixelConvention parse_pixel_convention(const std::string& text, const std::string& where) {
  if (text == "opencv") return PixelConvention::kOpenCv;
  if (text == "bop-toolkit") return PixelConvention::kBopToolkit;
  throw_input_error(where, "", "opencv or bop-toolkit", "\"" + text + "\"");
}

const char* pixel_convention_name(PixelConvention convention) {
  return convention == PixelConvention::kOpenCv ? "opencv" : "bop-toolkit";
}

Intrinsics sampling_camera(const Intrinsics& camera, PixelConvention convention) {
  Intrinsics sampled = camera;
  if (convention == PixelConvention::kBopToolkit) {
    sampled.cx -= 0.5;
    sampled.cy -= 0.5;
  }
  return sampled;
}

}  // namespace rdpn
