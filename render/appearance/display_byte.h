#pragma once
// 8-bit display values of linear intensities without a pow() per pixel: a monotone display
// curve (the sRGB curve, a 2.2 gamma) takes each byte value on an interval of linear values, so
// the byte of x is the number of the curve's step thresholds at or below x. The thresholds come
// from the curve itself (bisection on float bit patterns), so the table gives exactly the curve's
// own bytes wherever the curve is monotone.
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace rdpn {

class DisplayByteTable {
 public:
  /// `curve`: x in [0, 1] -> its byte, monotone non-decreasing, curve(0) = 0, stepping at most
  /// once in 256 consecutive float patterns (RDPN_CHECK).
  explicit DisplayByteTable(uint8_t (*curve)(float));

  /// curve(x) for x in [0, 1]; 0 below 0 and for NaN, curve(1) above 1. One look-up by the
  /// float's high bits (a bucket of 2^shift_ patterns holds at most one threshold) and one
  /// comparison with the threshold above the bucket's first byte.
  uint8_t operator()(float x) const {
    if (!(x > 0.f)) return 0;
    if (x >= 1.f) return top_;
    uint32_t bits;
    std::memcpy(&bits, &x, 4);
    const uint8_t k = bucket_[bits >> shift_];
    return static_cast<uint8_t>(k + (x >= threshold_[k + 1u] ? 1 : 0));
  }

 private:
  // threshold_[k] (1 <= k <= 255): the least float x in [0, 1] with curve(x) >= k (+inf if
  // none); threshold_[256] = +inf; threshold_[0] is not read.
  std::array<float, 257> threshold_{};
  std::vector<uint8_t> bucket_;  // curve() of each bucket's first float
  int shift_ = 0;
  uint8_t top_ = 0;  // curve(1)
};

/// round(255 * linear_to_srgb(x)) of x clamped to [0, 1] (materials.h), 0 for NaN.
uint8_t srgb_byte(float linear);
/// round(255 * x^(1 / 2.2)) of x clamped to [0, 1], 0 for NaN: the simple shading's display curve.
uint8_t gamma22_byte(float linear);

}  // namespace rdpn
