#include "render/appearance/display_byte.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "render/appearance/materials.h"
#include "render/util/error.h"

namespace rdpn {
namespace {

float float_of_bits(uint32_t bits) {
  float value;
  std::memcpy(&value, &bits, 4);
  return value;
}

uint32_t bits_of(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  return bits;
}

uint8_t srgb_curve(float x) {
  return static_cast<uint8_t>(std::lround(linear_to_srgb(x) * 255.f));
}

uint8_t gamma22_curve(float x) {
  return static_cast<uint8_t>(std::lround(std::pow(std::clamp(x, 0.f, 1.f), 1.f / 2.2f) * 255.f));
}

}  // namespace

DisplayByteTable::DisplayByteTable(uint8_t (*curve)(float)) {
  // Non-negative floats order as their bit patterns: bisect the patterns of [0, 1].
  const uint32_t one = bits_of(1.0f);
  top_ = curve(1.0f);
  threshold_.fill(std::numeric_limits<float>::infinity());
  for (int k = 1; k <= top_; ++k) {
    uint32_t low = 0, high = one;  // curve(high) >= k; find the least such pattern
    while (low < high) {
      const uint32_t middle = low + (high - low) / 2;
      if (curve(float_of_bits(middle)) >= k) {
        high = middle;
      } else {
        low = middle + 1;
      }
    }
    threshold_[k] = float_of_bits(low);
  }
  // The widest buckets of patterns that hold at most one threshold each.
  for (shift_ = 16; shift_ > 0; --shift_) {
    bool one_each = true;
    for (int k = 2; k <= top_ && one_each; ++k) {
      one_each = (bits_of(threshold_[k]) >> shift_) != (bits_of(threshold_[k - 1]) >> shift_);
    }
    if (one_each) break;
  }
  // A display curve of 256 levels steps far less often (sRGB and 2.2 gamma: shift 16 or less).
  RDPN_CHECK(shift_ >= 8) << "a display curve that steps more than once in 256 float patterns";
  bucket_.resize((one >> shift_) + 1);
  int k = 0;
  for (uint32_t b = 0; b < bucket_.size(); ++b) {
    const float first = float_of_bits(b << shift_);
    while (k < 255 && threshold_[k + 1] <= first) ++k;
    bucket_[b] = static_cast<uint8_t>(k);
  }
}

uint8_t srgb_byte(float linear) {
  static const DisplayByteTable table(srgb_curve);
  return table(linear);
}

uint8_t gamma22_byte(float linear) {
  static const DisplayByteTable table(gamma22_curve);
  return table(linear);
}

}  // namespace rdpn
