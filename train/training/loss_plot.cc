#include "train/training/loss_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "render/io/image_io.h"

namespace rdpn::train {

void write_loss_plot(const std::filesystem::path& file, const std::vector<int64_t>& steps,
                     const std::vector<LossSeries>& series) {
  const int width = 960, height = 540, left = 70, right = 170, top = 30, bottom = 50;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1e300, hi = -1e300;
  for (const auto& s : series)
    for (double v : s.values)
      if (v > 0 && std::isfinite(v)) {
        lo = std::min(lo, std::log10(v));
        hi = std::max(hi, std::log10(v));
      }
  if (lo > hi) lo = hi = 0;
  lo = std::floor(lo);
  hi = std::max(std::ceil(hi), lo + 1);
  const double x0 = steps.empty() ? 0 : static_cast<double>(steps.front());
  const double x1 = steps.size() < 2 ? x0 + 1 : static_cast<double>(steps.back());
  const auto px = [&](double step) {
    return left + static_cast<int>((step - x0) / (x1 - x0) * (width - left - right));
  };
  const auto py = [&](double log_value) {
    return top + static_cast<int>((hi - log_value) / (hi - lo) * (height - top - bottom));
  };
  const cv::Scalar grey(200, 200, 200), black(0, 0, 0);
  for (int e = static_cast<int>(lo); e <= static_cast<int>(hi); ++e) {
    cv::line(image, {left, py(e)}, {width - right, py(e)}, grey);
    cv::putText(image, "1e" + std::to_string(e), {8, py(e) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                black);
  }
  cv::rectangle(image, {left, top}, {width - right, height - bottom}, black);
  char label[64];
  for (int i = 0; i <= 4; ++i) {
    const double step = x0 + (x1 - x0) * i / 4;
    std::snprintf(label, sizeof(label), "%.0f", step);
    cv::putText(image, label, {px(step) - 10, height - bottom + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                black);
  }
  cv::putText(image, "step", {(width - right) / 2, height - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              black);
  static const cv::Scalar kColours[] = {{180, 119, 31}, {14, 127, 255},  {44, 160, 44},
                                        {40, 39, 214},  {189, 103, 148}, {75, 86, 140},
                                        {0, 0, 0},      {127, 127, 127}};
  for (size_t k = 0; k < series.size(); ++k) {
    const cv::Scalar colour = kColours[k % 8];
    std::vector<cv::Point> points;
    for (size_t i = 0; i < steps.size() && i < series[k].values.size(); ++i) {
      const double v = series[k].values[i];
      if (v > 0 && std::isfinite(v)) points.emplace_back(px(steps[i]), py(std::log10(v)));
    }
    if (points.size() >= 2)
      cv::polylines(image, points, false, colour, series[k].name == "total" ? 2 : 1, cv::LINE_AA);
    const int y = top + 20 + 22 * static_cast<int>(k);
    cv::line(image, {width - right + 10, y - 4}, {width - right + 40, y - 4}, colour, 2);
    cv::putText(image, series[k].name, {width - right + 48, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                black);
  }
  write_image(file, image);
}

}  // namespace rdpn::train
