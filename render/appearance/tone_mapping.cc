// Tone mapping of a linear image (tone_mapping.h), parallel over rows.
#include "render/appearance/tone_mapping.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>

#include "render/appearance/display_byte.h"
#include "render/util/error.h"

namespace rdpn {

cv::Mat tone_map_to_bgr(const cv::Mat& linear_rgb, float exposure, ToneMap tone_map) {
  RDPN_CHECK(linear_rgb.type() == CV_32FC3) << "linear image type " << linear_rgb.type();
  cv::Mat bgr(linear_rgb.rows, linear_rgb.cols, CV_8UC3);
  tbb::parallel_for(tbb::blocked_range<int>(0, linear_rgb.rows, 8), [&](const auto& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const auto* in = linear_rgb.ptr<cv::Vec3f>(v);
      auto* out = bgr.ptr<cv::Vec3b>(v);
      for (int u = 0; u < linear_rgb.cols; ++u) {
        for (int c = 0; c < 3; ++c) {
          float x = in[u][c] * exposure;
          if (!(x > 0.f)) x = 0.f;  // also NaN
          out[u][2 - c] = srgb_byte(std::min(tone_curve(x, tone_map), 1.f));
        }
      }
    }
  });
  return bgr;
}

}  // namespace rdpn
