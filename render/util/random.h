#pragma once
// Deterministic random numbers: every random choice of a scene comes from a generator seeded by
// (master seed, stream), e.g. stream = scene id. Our own distributions (not <random>'s, whose
// results differ between standard libraries), so the same seed gives the same scene everywhere.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

namespace rdpn {

/// SplitMix64 finaliser: a good 64-bit mix, used to derive seeds and per-pixel hashes.
inline uint64_t mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// xoshiro256** seeded from (seed, stream) through SplitMix64.
class Rng {
 public:
  Rng(uint64_t seed, uint64_t stream) {
    uint64_t state = mix64(seed) ^ mix64(stream + 0x632BE59BD9B4E019ull);
    for (uint64_t& word : s_) word = state = mix64(state);
  }

  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi] (inclusive).
  int uniform_int(int lo, int hi) {
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(next() % span);
  }
  /// Uniformly distributed rotation (Shoemake's method on unit quaternions).
  Eigen::Matrix3d rotation() {
    const double u1 = uniform(), u2 = uniform() * 2 * M_PI, u3 = uniform() * 2 * M_PI;
    const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    const Eigen::Quaterniond q(b * std::cos(u3), a * std::sin(u2), a * std::cos(u2),
                               b * std::sin(u3));
    return q.normalized().toRotationMatrix();
  }
  /// Uniform direction on the unit sphere.
  Eigen::Vector3d unit_vector() {
    const double z = uniform(-1, 1), phi = uniform() * 2 * M_PI;
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace rdpn
