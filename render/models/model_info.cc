// models_info.json entries computed from a mesh: exact diameter, bbox min and size.
//
// Diameter: the maximum distance over all vertex pairs, in double. Exact, with pruning: with
// r_i = |v_i - c| for any centre c, |v_i - v_j| <= r_i + r_j, so with the vertices sorted by r
// (descending) the scan over partners j of i stops as soon as r_i + r_j cannot beat the best
// distance found so far, and the scan over i stops once r_i + r_{i+1} cannot. A good first lower
// bound (iterated farthest points) makes most scans stop early; the worst case (a sphere) is the
// plain O(N^2) loop, vectorised and parallel.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include "render/models/object_db.h"
#include "render/util/error.h"

namespace rdpn {

namespace {

// Relative margin on the pruning bound: it absorbs the rounding of r_i + r_j, so a pair is only
// skipped when it cannot be the maximum.
constexpr double kBoundMargin = 1e-9;
constexpr size_t kBlock = 64;

void atomic_max(std::atomic<double>& target, double value) {
  double current = target.load(std::memory_order_relaxed);
  while (value > current &&
         !target.compare_exchange_weak(current, value, std::memory_order_relaxed)) {
  }
}

double exact_diameter(const std::vector<Eigen::Vector3f>& vertices, const Eigen::Vector3d& centre) {
  const size_t n = vertices.size();
  if (n < 2) return 0.0;
  std::vector<double> radius(n);
  for (size_t i = 0; i < n; ++i) radius[i] = (vertices[i].cast<double>() - centre).norm();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&radius](size_t a, size_t b) { return radius[a] > radius[b]; });
  std::vector<double> x(n), y(n), z(n), r(n);
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d v = vertices[order[k]].cast<double>();
    x[k] = v.x();
    y[k] = v.y();
    z[k] = v.z();
    r[k] = radius[order[k]];
  }
  auto squared = [&](size_t a, size_t b) {
    const double dx = x[a] - x[b];
    const double dy = y[a] - y[b];
    const double dz = z[a] - z[b];
    return dx * dx + dy * dy + dz * dz;
  };

  // Lower bound: a few rounds of "farthest vertex from the current one".
  double best = 0.0;
  size_t current = 0;
  for (int round = 0; round < 4; ++round) {
    size_t farthest = current;
    double farthest_d2 = -1.0;
    for (size_t k = 0; k < n; ++k) {
      const double d2 = squared(current, k);
      if (d2 > farthest_d2) {
        farthest_d2 = d2;
        farthest = k;
      }
    }
    best = std::max(best, farthest_d2);
    if (farthest == current) break;
    current = farthest;
  }

  std::atomic<double> best_d2(best);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n - 1, 16), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i != range.end(); ++i) {
          const double threshold =
              std::sqrt(best_d2.load(std::memory_order_relaxed)) * (1.0 - kBoundMargin);
          if (r[i] + r[i + 1] < threshold) return;  // every later pair is bounded by this too
          const double xi = x[i], yi = y[i], zi = z[i];
          double local = 0.0;
          for (size_t start = i + 1; start < n; start += kBlock) {
            if (r[i] + r[start] < threshold) break;  // r is descending: the rest cannot win
            const size_t stop = std::min(n, start + kBlock);
            for (size_t j = start; j < stop; ++j) {  // vectorised
              const double dx = x[j] - xi;
              const double dy = y[j] - yi;
              const double dz = z[j] - zi;
              const double d2 = dx * dx + dy * dy + dz * dz;
              local = d2 > local ? d2 : local;
            }
          }
          atomic_max(best_d2, local);
        }
      });
  return std::sqrt(best_d2.load());
}

}  // namespace

ModelInfo compute_model_info(const TriangleMesh& mesh) {
  RDPN_CHECK(!mesh.vertices_mm.empty()) << "compute_model_info on a mesh without vertices";
  ModelInfo info;
  Eigen::Vector3f lo = mesh.vertices_mm.front();
  Eigen::Vector3f hi = lo;
  for (const auto& v : mesh.vertices_mm) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  info.min_mm = lo.cast<double>();
  info.size_mm = hi.cast<double>() - lo.cast<double>();
  info.diameter_mm = exact_diameter(mesh.vertices_mm, info.bbox_centre_mm());
  return info;
}

}  // namespace rdpn
