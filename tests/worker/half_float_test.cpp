// float <-> binary16: exact round trips and round-to-nearest-even.
#include "worker/compositing/half_float.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace worker;

TEST(HalfFloat, EveryHalfRoundTrips) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = halfToFloat(uint16_t(h));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(halfToFloat(floatToHalf(f))));
      continue;
    }
    ASSERT_EQ(floatToHalf(f), uint16_t(h)) << std::hex << h;
  }
}

TEST(HalfFloat, KnownValues) {
  EXPECT_EQ(floatToHalf(1.0f), 0x3c00);
  EXPECT_EQ(floatToHalf(-2.0f), 0xc000);
  EXPECT_EQ(floatToHalf(65504.0f), 0x7bff);
  EXPECT_EQ(floatToHalf(65519.0f), 0x7bff);
  EXPECT_EQ(floatToHalf(65520.0f), 0x7c00);  // the tie rounds to even: Inf
  EXPECT_EQ(floatToHalf(INFINITY), 0x7c00);
  EXPECT_EQ(floatToHalf(std::ldexp(1.0f, -24)), 0x0001);
  EXPECT_EQ(floatToHalf(std::ldexp(1.0f, -25)), 0x0000);  // tie to even zero
  EXPECT_EQ(floatToHalf(std::ldexp(1.5f, -25)), 0x0001);
  EXPECT_EQ(floatToHalf(1.0f + std::ldexp(1.0f, -11)), 0x3c00);      // tie, even stays
  EXPECT_EQ(floatToHalf(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);  // tie, odd rounds up
  EXPECT_EQ(floatToHalf(-0.0f), 0x8000);
}

// Against a brute-force nearest: binary search over the ordered positive halves.
TEST(HalfFloat, RandomFloatsRoundToNearestEven) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> exponent(-27, 17), mantissa(1, 2);
  for (int i = 0; i < 200000; ++i) {
    const float f = std::ldexp(mantissa(rng), int(std::floor(exponent(rng))));
    uint16_t expected;
    if (f >= 65520.0f) {
      expected = 0x7c00;
    } else {
      uint32_t lo = 0, hi = 0x7bff;  // largest half <= f
      while (lo < hi) {
        const uint32_t mid = (lo + hi + 1) / 2;
        if (halfToFloat(uint16_t(mid)) <= f) lo = mid; else hi = mid - 1;
      }
      const double below = halfToFloat(uint16_t(lo));
      const double above = lo < 0x7bff ? halfToFloat(uint16_t(lo + 1)) : 65536.0;
      const double dl = double(f) - below, du = above - double(f);
      expected = uint16_t(dl < du ? lo : dl > du ? lo + 1 : ((lo & 1) ? lo + 1 : lo));
    }
    ASSERT_EQ(floatToHalf(f), expected) << f;
    ASSERT_EQ(floatToHalf(-f), uint16_t(expected | 0x8000));
  }
}
