#include "train/report/curve_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "render/io/image_io.h"
#include "render/util/error.h"

namespace rdpn::report {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200);

/// A tick step of 1, 2 or 5 times a power of ten giving about `target` intervals over `span`.
double nice_step(double span, int target) {
  const double raw = span / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw * 0.999) return m * power;
  }
  return 10 * power;
}

std::string tick_label(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, std::abs(value) < step * 1e-6 ? 0.0 : value);
  return text;
}

int text_width(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline).width;
}

}  // namespace

cv::Scalar curve_colour(size_t index) {
  static const cv::Scalar kTab10[] = {
      {180, 119, 31}, {14, 127, 255},  {44, 160, 44},   {40, 39, 214},  {189, 103, 148},
      {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
  if (index < 10) return kTab10[index];
  const double hue = std::fmod(static_cast<double>(index) * 0.618033988749895, 1.0) * 180.0;
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 220, index % 2 ? 230 : 170));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {double(c[0]), double(c[1]), double(c[2])};
}

cv::Mat make_curve_plot(const std::string& title, const std::string& x_label,
                        const std::vector<Curve>& curves, int width, int height) {
  if (width < 320 || height < 200) {
    throw_input_error("curve plot", "width x height", ">= 320 x 200",
                      std::to_string(width) + " x " + std::to_string(height));
  }
  // Horizontal range: the thresholds of all curves, widened to whole tick steps.
  double x_min = 1e300, x_max = -1e300;
  for (const Curve& curve : curves) {
    for (const auto& [x, y] : curve.points) {
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
    }
  }
  if (x_min > x_max) x_min = 0, x_max = 1;
  if (x_max - x_min < 1e-12 * std::max(1.0, std::abs(x_max))) {
    x_min -= 0.5 * std::max(1.0, std::abs(x_min));
    x_max += 0.5 * std::max(1.0, std::abs(x_max));
  }
  const double x_step = nice_step(x_max - x_min, 5);
  x_min = std::floor(x_min / x_step + 1e-9) * x_step;
  x_max = std::ceil(x_max / x_step - 1e-9) * x_step;

  // Layout: legend to the right sized to the longest label (at most a third of the width).
  const double legend_scale = 0.45;
  int legend_text = 0;
  for (const Curve& curve : curves) {
    legend_text = std::max(legend_text, text_width(curve.label, legend_scale));
  }
  const int right = curves.empty() ? 20 : std::min(width / 3, 20 + 38 + legend_text + 10);
  const int left = 64, top = 36, bottom = 52;
  const int plot_w = width - left - right, plot_h = height - top - bottom;
  const auto px = [&](double x) {
    return left + static_cast<int>(std::lround((x - x_min) / (x_max - x_min) * plot_w));
  };
  const auto py = [&](double y) {
    return top + static_cast<int>(std::lround((1.0 - std::clamp(y, 0.0, 1.0)) * plot_h));
  };

  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  // Grid and ticks.
  char text[64];
  for (int i = 0; i <= 5; ++i) {
    const double y = i * 0.2;
    cv::line(image, {left, py(y)}, {left + plot_w, py(y)}, kGrey);
    cv::line(image, {left - 4, py(y)}, {left, py(y)}, kBlack);
    std::snprintf(text, sizeof(text), "%.1f", y);
    cv::putText(image, text, {left - 8 - text_width(text, 0.45), py(y) + 5}, kFont, 0.45, kBlack, 1,
                cv::LINE_AA);
  }
  const int x_ticks = static_cast<int>(std::lround((x_max - x_min) / x_step));
  for (int i = 0; i <= x_ticks; ++i) {
    const double x = x_min + i * x_step;
    cv::line(image, {px(x), top}, {px(x), top + plot_h}, kGrey);
    cv::line(image, {px(x), top + plot_h}, {px(x), top + plot_h + 4}, kBlack);
    const std::string label = tick_label(x, x_step);
    cv::putText(image, label, {px(x) - text_width(label, 0.45) / 2, top + plot_h + 20}, kFont, 0.45,
                kBlack, 1, cv::LINE_AA);
  }
  cv::rectangle(image, {left, top}, {left + plot_w, top + plot_h}, kBlack);
  // Titles: the plot's on top, the axes' below and (rotated) at the left.
  cv::putText(image, title, {std::max(4, (width - text_width(title, 0.6)) / 2), 24}, kFont, 0.6,
              kBlack, 1, cv::LINE_AA);
  cv::putText(image, x_label,
              {std::max(4, left + (plot_w - text_width(x_label, 0.5)) / 2), height - 10}, kFont,
              0.5, kBlack, 1, cv::LINE_AA);
  {
    const std::string y_label = "accuracy";
    cv::Mat strip(22, plot_h, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(strip, y_label, {std::max(0, (plot_h - text_width(y_label, 0.5)) / 2), 16}, kFont,
                0.5, kBlack, 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    rotated.copyTo(image(cv::Rect(4, top, rotated.cols, rotated.rows)));
  }
  // Curves and legend.
  for (size_t k = 0; k < curves.size(); ++k) {
    const cv::Scalar colour = curve_colour(k);
    std::vector<std::pair<double, double>> sorted;
    for (const auto& [x, y] : curves[k].points) {
      if (std::isfinite(x) && std::isfinite(y)) sorted.emplace_back(x, y);
    }
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<cv::Point> points;
    for (const auto& [x, y] : sorted) points.emplace_back(px(x), py(y));
    if (points.size() >= 2) cv::polylines(image, points, false, colour, 2, cv::LINE_AA);
    if (points.size() <= 30) {
      for (const cv::Point& p : points) cv::circle(image, p, 3, colour, cv::FILLED, cv::LINE_AA);
    }
    const int y = top + 16 + 20 * static_cast<int>(k);
    if (y > top + plot_h) continue;  // more curves than the legend has room for
    const int x = left + plot_w + 12;
    cv::line(image, {x, y - 4}, {x + 28, y - 4}, colour, 2, cv::LINE_AA);
    cv::putText(image, curves[k].label, {x + 36, y}, kFont, legend_scale, kBlack, 1, cv::LINE_AA);
  }
  return image;
}

void write_curve_plot(const std::filesystem::path& png, const std::string& title,
                      const std::string& x_label, const std::vector<Curve>& curves, int width,
                      int height) {
  write_image(png, make_curve_plot(title, x_label, curves, width, height));
}

}  // namespace rdpn::report
