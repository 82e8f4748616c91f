#pragma once
// From linear radiance to display values: exposure, a tone curve and the sRGB curve. Linear
// values are the PBR renderer's radiance (pbr_renderer.h), RGB; display values are in [0, 1]
// (8-bit after rounding).
#include <Eigen/Core>
#include <algorithm>
#include <opencv2/core.hpp>

#include "render/appearance/materials.h"

namespace rdpn {

enum class ToneMap : int {
  kClamp = 0,     // clamp to [0, 1]
  kReinhard = 1,  // x / (1 + x) per channel
  kAces = 2,      // Narkowicz's ACES filmic fit
};

/// The tone curve of `tone_map` at x >= 0 (exposure applied); kClamp leaves x (clamped later).
inline float tone_curve(float x, ToneMap tone_map) {
  switch (tone_map) {
    case ToneMap::kClamp:
      return x;
    case ToneMap::kReinhard:
      return x / (1.f + x);
    case ToneMap::kAces:
      return (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  }
  return x;
}

/// Display luma (what the adaptive sampler measures noise in): exposure, tone map, sRGB curve.
inline float display_luma(const Eigen::Vector3f& rgb, float exposure, ToneMap tone_map) {
  const float y = exposure * (0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z());
  return linear_to_srgb(std::min(tone_curve(std::max(y, 0.f), tone_map), 1.f));
}

/// Linear RGB (CV_32FC3) -> CV_8UC3 BGR: exposure, tone map, sRGB curve, rounding.
cv::Mat tone_map_to_bgr(const cv::Mat& linear_rgb, float exposure, ToneMap tone_map);

}  // namespace rdpn
