#include "render/scene/camera_presets.h"

#include "render/util/error.h"

namespace rdpn {

Intrinsics intrinsics_preset(const std::string& name, const std::string& where) {
  if (name == "lm" || name == "lmo") return Intrinsics::lmo();  // the same Primesense camera
  if (name == "ycbv") {
    Intrinsics k;
    k.fx = 1066.778;
    k.fy = 1067.487;
    k.cx = 312.9869;
    k.cy = 241.3109;
    k.width = 640;
    k.height = 480;
    return k;
  }
  throw_input_error(where, "",
                    "an intrinsics preset (lm, lmo, ycbv) or a map {fx, fy, cx, cy, width, height}",
                    "'" + name + "'");
}

Intrinsics resize_intrinsics(const Intrinsics& k, int width, int height) {
  const double sx = static_cast<double>(width) / k.width;
  const double sy = static_cast<double>(height) / k.height;
  Intrinsics out = k;
  out.fx = k.fx * sx;
  out.fy = k.fy * sy;
  out.cx = (k.cx + 0.5) * sx - 0.5;
  out.cy = (k.cy + 0.5) * sy - 0.5;
  out.width = width;
  out.height = height;
  return out;
}

}  // namespace rdpn
