// Farthest point sampling and the nearest-anchor query (DESIGN.md section 3, "Anchors").
//
// Both use the squared distance computed in float as (dx*dx + dy*dy) + dz*dz. Contraction into
// fused multiply-adds is switched off for this file so that the result is the same on every
// target (-march=native included), which is what makes the tie rule exact and reproducible.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("fp-contract=off")
#elif defined(__clang__)
#pragma clang fp contract(off)
#endif

#include "render/geometry/anchors.h"

#include <limits>
#include <string>

#include "render/util/error.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace rdpn {

namespace {

constexpr size_t kLanes = 8;  // anchors per step of the vectorised scan (two SSE registers)

inline float squared_distance(float x, float y, float z, const Eigen::Vector3f& p) {
  const float dx = x - p.x();
  const float dy = y - p.y();
  const float dz = z - p.z();
  return (dx * dx + dy * dy) + dz * dz;
}

}  // namespace

std::vector<Eigen::Vector3f> farthest_point_anchors(const std::vector<Eigen::Vector3f>& vertices_mm,
                                                    const Eigen::Vector3f& bbox_centre_mm, int k) {
  if (k < 1 || k > kMaxAnchors) {
    throw_input_error("anchors", "K", "1.." + std::to_string(kMaxAnchors), std::to_string(k));
  }
  const size_t n = vertices_mm.size();
  if (static_cast<size_t>(k) > n) {
    throw_input_error("anchors", "K", "at most the number of vertices (" + std::to_string(n) + ")",
                      std::to_string(k));
  }
  std::vector<float> x(n), y(n), z(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = vertices_mm[i].x();
    y[i] = vertices_mm[i].y();
    z[i] = vertices_mm[i].z();
  }

  // Start: the vertex farthest from the bbox centre (ties: lowest index).
  size_t chosen = 0;
  float farthest = -1.0f;
  for (size_t i = 0; i < n; ++i) {
    const float d = squared_distance(x[i], y[i], z[i], bbox_centre_mm);
    if (d > farthest) {
      farthest = d;
      chosen = i;
    }
  }

  std::vector<Eigen::Vector3f> anchors;
  anchors.reserve(static_cast<size_t>(k));
  std::vector<float> min_distance(n, std::numeric_limits<float>::infinity());
  for (int a = 0; a < k; ++a) {
    const Eigen::Vector3f anchor = vertices_mm[chosen];
    anchors.push_back(anchor);
    if (a + 1 == k) break;
    float* md = min_distance.data();
    for (size_t i = 0; i < n; ++i) {  // vectorised: running distance to the chosen set
      const float d = squared_distance(x[i], y[i], z[i], anchor);
      md[i] = d < md[i] ? d : md[i];
    }
    float best = -1.0f;
    for (size_t i = 0; i < n; ++i) {
      if (md[i] > best) {
        best = md[i];
        chosen = i;
      }
    }
    if (!(best > 0.0f)) {
      throw_input_error("anchors", "K",
                        "at most the number of distinct vertices (" + std::to_string(a + 1) + ")",
                        std::to_string(k));
    }
  }
  return anchors;
}

AnchorSet::AnchorSet(std::vector<Eigen::Vector3f> anchors_mm) : anchors_(std::move(anchors_mm)) {
  const size_t padded = (anchors_.size() + kLanes - 1) / kLanes * kLanes;
  // NaN padding: its distance compares false with everything, so it is never chosen.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  x_.assign(padded, nan);
  y_.assign(padded, nan);
  z_.assign(padded, nan);
  for (size_t i = 0; i < anchors_.size(); ++i) {
    x_[i] = anchors_[i].x();
    y_[i] = anchors_[i].y();
    z_[i] = anchors_[i].z();
  }
}

int AnchorSet::nearest(const Eigen::Vector3f& xyz_obj_mm) const {
  RDPN_CHECK(!anchors_.empty()) << "nearest() on an empty AnchorSet";
  const size_t padded = x_.size();
#if defined(__SSE2__)
  const __m128 px = _mm_set1_ps(xyz_obj_mm.x());
  const __m128 py = _mm_set1_ps(xyz_obj_mm.y());
  const __m128 pz = _mm_set1_ps(xyz_obj_mm.z());
  __m128 best0 = _mm_set1_ps(std::numeric_limits<float>::infinity());
  __m128 best1 = best0;
  __m128i best_index0 = _mm_setzero_si128();
  __m128i best_index1 = _mm_setzero_si128();
  __m128i index0 = _mm_setr_epi32(0, 1, 2, 3);
  __m128i index1 = _mm_setr_epi32(4, 5, 6, 7);
  const __m128i step = _mm_set1_epi32(static_cast<int>(kLanes));
  for (size_t i = 0; i < padded; i += kLanes) {
    const __m128 dx0 = _mm_sub_ps(_mm_loadu_ps(&x_[i]), px);
    const __m128 dy0 = _mm_sub_ps(_mm_loadu_ps(&y_[i]), py);
    const __m128 dz0 = _mm_sub_ps(_mm_loadu_ps(&z_[i]), pz);
    const __m128 dx1 = _mm_sub_ps(_mm_loadu_ps(&x_[i + 4]), px);
    const __m128 dy1 = _mm_sub_ps(_mm_loadu_ps(&y_[i + 4]), py);
    const __m128 dz1 = _mm_sub_ps(_mm_loadu_ps(&z_[i + 4]), pz);
    const __m128 d0 =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx0, dx0), _mm_mul_ps(dy0, dy0)), _mm_mul_ps(dz0, dz0));
    const __m128 d1 =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx1, dx1), _mm_mul_ps(dy1, dy1)), _mm_mul_ps(dz1, dz1));
    const __m128 closer0 = _mm_cmplt_ps(d0, best0);  // strict: ties keep the lower index
    const __m128 closer1 = _mm_cmplt_ps(d1, best1);
    best0 = _mm_or_ps(_mm_and_ps(closer0, d0), _mm_andnot_ps(closer0, best0));
    best1 = _mm_or_ps(_mm_and_ps(closer1, d1), _mm_andnot_ps(closer1, best1));
    const __m128i mask0 = _mm_castps_si128(closer0);
    const __m128i mask1 = _mm_castps_si128(closer1);
    best_index0 = _mm_or_si128(_mm_and_si128(mask0, index0), _mm_andnot_si128(mask0, best_index0));
    best_index1 = _mm_or_si128(_mm_and_si128(mask1, index1), _mm_andnot_si128(mask1, best_index1));
    index0 = _mm_add_epi32(index0, step);
    index1 = _mm_add_epi32(index1, step);
  }
  alignas(16) float best[kLanes];
  alignas(16) int32_t best_index[kLanes];
  _mm_store_ps(best, best0);
  _mm_store_ps(best + 4, best1);
  _mm_store_si128(reinterpret_cast<__m128i*>(best_index), best_index0);
  _mm_store_si128(reinterpret_cast<__m128i*>(best_index + 4), best_index1);
  float winner = best[0];
  int32_t winner_index = best_index[0];
  for (size_t lane = 1; lane < kLanes; ++lane) {
    if (best[lane] < winner || (best[lane] == winner && best_index[lane] < winner_index)) {
      winner = best[lane];
      winner_index = best_index[lane];
    }
  }
  return static_cast<int>(winner_index);
#else
  int winner_index = 0;
  float winner = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < padded; ++i) {
    const float d = squared_distance(x_[i], y_[i], z_[i], xyz_obj_mm);
    if (d < winner) {
      winner = d;
      winner_index = static_cast<int>(i);
    }
  }
  return winner_index;
#endif
}

}  // namespace rdpn
