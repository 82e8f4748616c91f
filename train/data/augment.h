#pragma once
// Training-time augmentation of one crop. Every choice comes from the caller's Rng, so a sample
// is the same for the same seed whatever the thread that makes it.
#include <opencv2/core.hpp>

#include "render/util/random.h"

namespace rdpn::train {

struct AugmentOptions {
  bool enabled = true;
  double colour_prob = 0.8;      // chance that the colour jitter below is applied at all
  double brightness = 0.2;       // value x U[1 - b, 1 + b]
  double contrast = 0.2;         // around the mean, x U[1 - c, 1 + c]
  double saturation = 0.2;       // blend with grey, x U[1 - s, 1 + s]
  double hue = 0.03;             // hue shift U[-h, h] of a full turn
  double blur_prob = 0.2;        // Gaussian blur, sigma U[0.3, 1.2] px
  double noise_sigma = 4.0;      // additive Gaussian noise on 0..255, sigma U[0, noise_sigma]
  double depth_noise_mm = 2.0;   // additive Gaussian depth noise, sigma U[0, depth_noise_mm]
  double depth_dropout = 0.01;   // chance that a depth pixel is set to 0 (missing)
  double background_prob = 0.3;  // chance that pixels with no object are replaced by noise
};

/// Colour jitter, blur and noise of an 8-bit BGR crop, in place.
void augment_colour(cv::Mat& bgr, const AugmentOptions& options, Rng& rng);
/// Depth noise and dropout of a CV_32F depth crop (mm, 0 = none), in place; 0 stays 0.
void augment_depth(cv::Mat& depth_mm, const AugmentOptions& options, Rng& rng);
/// With probability background_prob, replaces the BGR pixels where `background` (CV_8U, non-zero
/// = no object at all, from the label file) by smooth random colour noise. Depth is kept: the
/// scene behind the objects still has the geometry the sensor measured.
void replace_background(cv::Mat& bgr, const cv::Mat& background, const AugmentOptions& options,
                        Rng& rng);

/// Standard normal from two uniforms (Box-Muller), for the noise above.
double gaussian(Rng& rng);

}  // namespace rdpn::train
