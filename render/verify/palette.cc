#include "render/verify/palette.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace rdpn {

namespace {

cv::Vec3b golden_hue(int index) {
  const double hue = std::fmod(index * 0.618033988749895, 1.0) * 180.0;  // OpenCV hue: 0..180
  const int value = (index / 7) % 2 == 0 ? 255 : 190;
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 200, value));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

}  // namespace

cv::Vec3b anchor_colour(int anchor) {
  return golden_hue(anchor);
}

cv::Vec3b instance_colour(int gt_id) {
  return golden_hue(3 * gt_id + 1);
}

}  // namespace rdpn
