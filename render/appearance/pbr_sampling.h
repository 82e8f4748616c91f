#pragma once
// Internal to render/appearance: the PBR integrator's per-pixel random numbers. Every value is a
// hash of (frame seed, pixel, sample, purpose), so a pixel's samples do not depend on which
// thread renders it or in which order. 2-D samples are stratified on a near-square grid whose
// cells are visited in a hashed permutation order (Kensler's correlated multi-jittering).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "render/util/random.h"

namespace rdpn::pbr {

/// What a hash is for: one independent stream per purpose.
enum Purpose : uint64_t {
  kPixelJitter = 1,
  kAreaLight = 2,
  kBounce = 3,
  kBounceAreaLight = 4,
  kLobeSample = 5,  // + the area light purpose: the GGX reflection of multiple importance sampling
  kPermutation = 16,  // + purpose: the stratum permutation of that purpose
};

inline uint64_t hash3(uint64_t key, uint64_t sample, uint64_t purpose) {
  return mix64(key ^ mix64(sample * 0x9E3779B97F4A7C15ull + purpose * 0xD1B54A32D192ED03ull));
}

// Two uniforms in [0, 1) from the 64 bits of one hash.
inline void two_uniforms(uint64_t h, float& a, float& b) {
  a = static_cast<float>(h >> 40) * 0x1.0p-24f;
  b = static_cast<float>((h >> 8) & 0xFFFFFFu) * 0x1.0p-24f;
}

/// Kensler's hashed permutation of [0, l) (Correlated Multi-Jittered Sampling, 2013).
uint32_t permute(uint32_t i, uint32_t l, uint32_t p);

// Strata of a near-square grid holding `count` cells (some left over when count is not a square).
struct Strata {
  uint32_t count = 1, grid = 1;
  explicit Strata(int n) : count(static_cast<uint32_t>(std::max(n, 1))) {
    grid = static_cast<uint32_t>(std::ceil(std::sqrt(static_cast<double>(count))));
  }
};

// Stratified 2-D point of stratum `index` (cells visited in the order of a hashed permutation
// seeded by `perm_seed`, jittered inside the cell by the two uniforms of `jitter_hash`).
inline void stratified(const Strata& strata, uint32_t index, uint32_t perm_seed,
                       uint64_t jitter_hash, float& x, float& y) {
  const uint32_t cell = permute(index, strata.grid * strata.grid, perm_seed);
  float jx, jy;
  two_uniforms(jitter_hash, jx, jy);
  const float inv = 1.f / static_cast<float>(strata.grid);
  x = (static_cast<float>(cell % strata.grid) + jx) * inv;
  y = (static_cast<float>(cell / strata.grid) + jy) * inv;
}

/// Point `index` of a 2-D Sobol (0, 2)-sequence, Owen-scrambled and shuffled by `seed` (Burley,
/// "Practical Hash-based Owen Scrambling", 2020): every prefix of 2^k points (k >= 0) has one
/// point in each of the 2^k cells of every elementary grid (2^a x 2^b, a + b = k), whatever the
/// total count, so a pixel stopped early by adaptive sampling keeps well spread samples.
void progressive_point(uint32_t index, uint32_t seed, float& x, float& y);

/// The 2-D sample `index` of a pixel's stream seeded by `seed`: progressive_point when
/// `progressive`, else stratified over `strata` (with `jitter_hash` inside the cell).
inline void sample_2d(bool progressive, const Strata& strata, uint32_t index, uint32_t seed,
                      uint64_t jitter_hash, float& x, float& y) {
  if (progressive) {
    progressive_point(index, seed, x, y);
  } else {
    stratified(strata, index, seed, jitter_hash, x, y);
  }
}

/// Cosine-weighted direction around unit n from (x, y) in [0, 1)^2 (unit, same frame as n).
Eigen::Vector3f cosine_direction(const Eigen::Vector3f& n, float x, float y);

}  // namespace rdpn::pbr
