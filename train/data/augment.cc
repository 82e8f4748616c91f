#include "train/data/augment.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace rdpn::train {

double gaussian(Rng& rng) {
  const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

void augment_colour(cv::Mat& bgr, const AugmentOptions& options, Rng& rng) {
  if (!options.enabled) return;
  cv::Mat image;
  bgr.convertTo(image, CV_32FC3);
  if (rng.uniform() < options.colour_prob) {
    const double brightness = rng.uniform(1 - options.brightness, 1 + options.brightness);
    const double contrast = rng.uniform(1 - options.contrast, 1 + options.contrast);
    const double saturation = rng.uniform(1 - options.saturation, 1 + options.saturation);
    const double hue = rng.uniform(-options.hue, options.hue);
    image *= brightness;
    const cv::Scalar mean = cv::mean(image);
    const double grey_mean = (mean[0] + mean[1] + mean[2]) / 3.0;
    image = (image - cv::Scalar::all(grey_mean)) * contrast + cv::Scalar::all(grey_mean);
    cv::Mat grey, grey3;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    cv::cvtColor(grey, grey3, cv::COLOR_GRAY2BGR);
    cv::addWeighted(image, saturation, grey3, 1 - saturation, 0, image);
    if (hue != 0) {
      cv::Mat clipped, hsv;
      cv::min(cv::max(image, 0.0), 255.0, clipped);
      clipped /= 255.0;
      cv::cvtColor(clipped, hsv, cv::COLOR_BGR2HSV);  // H in degrees for float input
      std::vector<cv::Mat> channels;
      cv::split(hsv, channels);
      channels[0] += 360.0 * hue;
      for (int v = 0; v < channels[0].rows; ++v) {
        float* h = channels[0].ptr<float>(v);
        for (int u = 0; u < channels[0].cols; ++u) h[u] = std::fmod(h[u] + 360.0f, 360.0f);
      }
      cv::merge(channels, hsv);
      cv::cvtColor(hsv, image, cv::COLOR_HSV2BGR);
      image *= 255.0;
    }
  }
  if (rng.uniform() < options.blur_prob) {
    const double sigma = rng.uniform(0.3, 1.2);
    cv::GaussianBlur(image, image, cv::Size(0, 0), sigma);
  }
  if (options.noise_sigma > 0) {
    const double sigma = rng.uniform(0, options.noise_sigma);
    float* p = image.ptr<float>(0);
    const size_t count = image.total() * 3;
    for (size_t i = 0; i < count; ++i) p[i] += static_cast<float>(sigma * gaussian(rng));
  }
  image.convertTo(bgr, CV_8UC3);  // saturating
}

void augment_depth(cv::Mat& depth_mm, const AugmentOptions& options, Rng& rng) {
  if (!options.enabled) return;
  const double sigma = rng.uniform(0, options.depth_noise_mm);
  for (int v = 0; v < depth_mm.rows; ++v) {
    float* d = depth_mm.ptr<float>(v);
    for (int u = 0; u < depth_mm.cols; ++u) {
      if (d[u] <= 0) continue;
      if (rng.uniform() < options.depth_dropout) {
        d[u] = 0;
        continue;
      }
      d[u] = std::max(1.0f, d[u] + static_cast<float>(sigma * gaussian(rng)));
    }
  }
}

void replace_background(cv::Mat& bgr, const cv::Mat& background, const AugmentOptions& options,
                        Rng& rng) {
  if (!options.enabled || rng.uniform() >= options.background_prob) return;
  // Smooth noise: a tiny random image scaled up with bilinear interpolation.
  const int cells = rng.uniform_int(2, 8);
  cv::Mat small(cells, cells, CV_8UC3);
  for (int i = 0; i < cells * cells * 3; ++i)
    small.data[i] = static_cast<uint8_t>(rng.next() & 255);
  cv::Mat noise;
  cv::resize(small, noise, bgr.size(), 0, 0, cv::INTER_LINEAR);
  noise.copyTo(bgr, background);
}

}  // namespace rdpn::train
