#include "render/appearance/display_byte.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "render/appearance/materials.h"

namespace rdpn {
namespace {

uint8_t srgb_by_pow(float x) {
  return static_cast<uint8_t>(std::lround(linear_to_srgb(x) * 255.f));
}

uint8_t gamma22_by_pow(float x) {
  return static_cast<uint8_t>(std::lround(std::pow(std::clamp(x, 0.f, 1.f), 1.f / 2.2f) * 255.f));
}

float float_of_bits(uint32_t bits) {
  float x;
  std::memcpy(&x, &bits, 4);
  return x;
}

// Every 61st float pattern of [0, 1] (about 17 million, every bucket of the table many times),
// and the patterns around each step of the curve, against the pow() the table replaces.
template <typename Table, typename Reference>
void expect_same_bytes(Table table, Reference reference, const char* name) {
  const uint32_t one = 0x3f800000u;
  size_t checked = 0, wrong = 0;
  auto check = [&](uint32_t bits) {
    const float x = float_of_bits(bits);
    ++checked;
    if (table(x) != reference(x)) {
      if (++wrong <= 5) {
        ADD_FAILURE() << name << "(" << x << "): " << int(table(x)) << ", pow gives "
                      << int(reference(x));
      }
    }
  };
  for (uint32_t bits = 0; bits <= one; bits += 61) check(bits);
  // Around each step: the byte changes between consecutive patterns there.
  uint8_t before = 0;
  for (uint32_t bits = 0; bits <= one; bits += 4096) {
    const uint8_t now = reference(float_of_bits(bits));
    if (now != before) {
      for (uint32_t b = bits - 4096; b <= bits; ++b) check(b);
      before = now;
    }
  }
  EXPECT_EQ(wrong, 0u) << name << ": " << checked << " floats checked";
  EXPECT_GT(checked, 17000000u);
}

TEST(DisplayByte, SrgbTableGivesThePowCurvesBytes) {
  expect_same_bytes(srgb_byte, srgb_by_pow, "srgb_byte");
}

TEST(DisplayByte, GammaTableGivesThePowCurvesBytes) {
  expect_same_bytes(gamma22_byte, gamma22_by_pow, "gamma22_byte");
}

TEST(DisplayByte, OutOfRangeAndNanAreClamped) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (auto* byte : {&srgb_byte, &gamma22_byte}) {
    EXPECT_EQ(byte(-1.f), 0);
    EXPECT_EQ(byte(-0.f), 0);
    EXPECT_EQ(byte(-inf), 0);
    EXPECT_EQ(byte(nan), 0);
    EXPECT_EQ(byte(1.f), 255);
    EXPECT_EQ(byte(7.5f), 255);
    EXPECT_EQ(byte(inf), 255);
    EXPECT_EQ(byte(std::numeric_limits<float>::denorm_min()), 0);
  }
  EXPECT_EQ(srgb_byte(0.5f), srgb_by_pow(0.5f));
  EXPECT_EQ(srgb_byte(0.5f), 188);  // the sRGB curve's byte of linear 0.5
}

}  // namespace
}  // namespace rdpn
