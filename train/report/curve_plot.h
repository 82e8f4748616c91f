#pragma once
// Accuracy-threshold curves (e.g. ADD(-S) accuracy against the threshold) as a PNG, drawn with
// OpenCV in the look of train/training/loss_plot.h: white background, grey grid, one coloured line
// per curve, legend at the right.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace rdpn::report {

struct Curve {
  std::string label;
  std::vector<std::pair<double, double>> points;  // (threshold, accuracy in [0, 1])
};

/// The plot as a CV_8UC3 BGR image of width x height: horizontal axis over the thresholds of
/// all curves (a "nice" range, [0, 1] when there are none), vertical axis accuracy [0, 1]; ticks
/// with numbers on both, axis titles (x_label; "accuracy"), the title on top, a legend with one
/// colour per curve (curve_colour(index)). Points are drawn in threshold order;
/// non-finite points are skipped, accuracies outside [0, 1] clipped to the frame; a curve with
/// one point is drawn as a dot. Throws rdpn::Error unless width >= 320 and height >= 200.
cv::Mat make_curve_plot(const std::string& title, const std::string& x_label,
                        const std::vector<Curve>& curves, int width = 800, int height = 500);

/// make_curve_plot written atomically to `png` (PNG, or JPEG by extension).
void write_curve_plot(const std::filesystem::path& png, const std::string& title,
                      const std::string& x_label, const std::vector<Curve>& curves, int width = 800,
                      int height = 500);

/// The colour of curve `index` in these plots (BGR): matplotlib's tab10 first, then golden-ratio
/// hues.
cv::Scalar curve_colour(size_t index);

}  // namespace rdpn::report
