#include "train/metrics/accuracy.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "render/util/error.h"

namespace rdpn::metrics {
namespace {

void check_errors(const std::vector<double>& errors) {
  for (double e : errors) RDPN_CHECK(!(e < 0)) << "negative error " << e;
}

/// numpy.arange(first, ..., step) values: first + i step, i = 0..count-1.
std::vector<double> arange(double first, double step, int count, double scale) {
  std::vector<double> values;
  for (int i = 0; i < count; ++i) values.push_back((first + i * step) * scale);
  return values;
}

}  // namespace

double recall(const std::vector<double>& errors, double threshold) {
  check_errors(errors);
  if (errors.empty()) return 0.0;
  const auto hits =
      std::count_if(errors.begin(), errors.end(), [threshold](double e) { return e < threshold; });
  return static_cast<double>(hits) / static_cast<double>(errors.size());
}

double auc(const std::vector<double>& errors, double max_threshold) {
  check_errors(errors);
  RDPN_CHECK(max_threshold > 0 && std::isfinite(max_threshold)) << "max " << max_threshold;
  // PoseCNN: D(D > max) = inf; d = sort(D); accuracy = (1..n) / n; VOCap(d, accuracy) keeps the
  // finite entries: mrec = [0; d; max], mpre = [0; accuracy; accuracy(end)], running max of mpre,
  // area = sum over changes of mrec of (mrec(i) - mrec(i-1)) mpre(i), divided by max.
  const size_t n = errors.size();
  std::vector<double> kept;
  for (double e : errors) {
    if (e <= max_threshold) kept.push_back(e);  // drops +inf and NaN too
  }
  if (kept.empty()) return 0.0;
  std::sort(kept.begin(), kept.end());
  double area = 0, previous = 0;
  for (size_t i = 0; i < kept.size(); ++i) {
    area += (kept[i] - previous) * static_cast<double>(i + 1) / static_cast<double>(n);
    previous = kept[i];
  }
  area += (max_threshold - previous) * static_cast<double>(kept.size()) / static_cast<double>(n);
  return area / max_threshold;
}

std::vector<std::pair<double, double>> accuracy_curve(const std::vector<double>& errors,
                                                      double max_threshold, int steps) {
  RDPN_CHECK(steps >= 1) << "steps " << steps;
  std::vector<std::pair<double, double>> curve;
  curve.reserve(static_cast<size_t>(steps) + 1);
  for (int i = 0; i <= steps; ++i) {
    const double threshold = max_threshold * i / steps;
    curve.emplace_back(threshold, recall(errors, threshold));
  }
  return curve;
}

std::vector<double> bop19_mssd_thresholds(double diameter_mm) {
  return arange(0.05, 0.05, 10, diameter_mm);
}

std::vector<double> bop19_mspd_thresholds(int image_width) {
  std::vector<double> values = arange(5, 5, 10, 1.0);
  for (double& v : values) v = v * image_width / 640.0;
  return values;
}

std::vector<double> bop19_vsd_correct_thresholds() {
  return arange(0.05, 0.05, 10, 1.0);
}

double average_recall(const std::vector<double>& errors, const std::vector<double>& thresholds) {
  RDPN_CHECK(!thresholds.empty()) << "average_recall needs thresholds";
  double sum = 0;
  for (double th : thresholds) sum += recall(errors, th);
  return sum / static_cast<double>(thresholds.size());
}

double average_recall_vsd(const std::vector<std::vector<double>>& errors,
                          const std::vector<double>& thetas) {
  RDPN_CHECK(!thetas.empty()) << "average_recall_vsd needs thetas";
  if (errors.empty()) return 0.0;
  const size_t taus = errors.front().size();
  RDPN_CHECK(taus >= 1) << "VSD errors without taus";
  double sum = 0;
  for (size_t j = 0; j < taus; ++j) {
    std::vector<double> column;
    column.reserve(errors.size());
    for (const auto& row : errors) {
      RDPN_CHECK(row.size() == taus) << "VSD rows of " << row.size() << " and " << taus << " taus";
      column.push_back(row[j]);
    }
    sum += average_recall(column, thetas);
  }
  return sum / static_cast<double>(taus);
}

}  // namespace rdpn::metrics
