// float <-> binary16: exact round trips and round-to-nearest-even; the row
// loops of compositing against their scalar references.
#include "worker/compositing/half_float.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "worker/compositing/pixel_rows.h"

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

// The row loops of compositing (pixel_rows.h) against their scalar
// references, bit for bit: whichever path the CPU takes (F16C or not).
namespace {

uint32_t bitsOf(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

}  // namespace

TEST(PixelRows, HalfToFloatRowsEqualScalarForEveryHalf) {
  std::vector<uint16_t> halves(0x10000);
  for (uint32_t h = 0; h < 0x10000; ++h) halves[h] = uint16_t(h);
  // Odd lengths and offsets reach the tails of the vector loops.
  for (size_t start : {size_t(0), size_t(4)})
    for (size_t n : {size_t(16384 - 1), size_t(1), size_t(3)}) {
      std::vector<farm::RGBA> fast(n), slow(n);
      halfRowToFloat(halves.data() + start, fast.data(), n);
      halfRowToFloatScalar(halves.data() + start, slow.data(), n);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c)
          ASSERT_EQ(bitsOf((&fast[i].r)[c]), bitsOf((&slow[i].r)[c])) << halfRowPath() << " half " << start + 4 * i + c;
    }
}

TEST(PixelRows, FloatToHalfRowsEqualScalar) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<uint32_t> bits;
  std::vector<float> values = {0.0f, -0.0f, 1.0f, 65504.0f, 65519.0f, 65520.0f, INFINITY, -INFINITY, NAN,
                               std::ldexp(1.0f, -24), std::ldexp(1.0f, -25), std::ldexp(1.5f, -25),
                               std::ldexp(1.0f, -14), std::ldexp(1.0f, -15), 1.0f + std::ldexp(1.0f, -11)};
  for (int i = 0; i < 200000; ++i) {
    const uint32_t u = bits(rng);
    float f;
    std::memcpy(&f, &u, sizeof f);  // every pattern: NaN payloads, subnormals, both signs
    values.push_back(f);
  }
  while (values.size() % 4) values.push_back(0.5f);
  const size_t n = values.size() / 4;
  std::vector<farm::RGBA> px(n);
  for (size_t i = 0; i < n; ++i) px[i] = {values[4 * i], values[4 * i + 1], values[4 * i + 2], values[4 * i + 3]};
  for (size_t len : {n, n - 1, size_t(1)}) {
    std::vector<uint16_t> fast(4 * len), slow(4 * len);
    floatRowToHalf(px.data(), fast.data(), len);
    floatRowToHalfScalar(px.data(), slow.data(), len);
    for (size_t i = 0; i < 4 * len; ++i)
      ASSERT_EQ(fast[i], slow[i]) << halfRowPath() << " float bits " << std::hex << bitsOf(values[i]);
  }
}

TEST(PixelRows, OverRowEqualsOverPerPixel) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  for (size_t n = 0; n < 19; ++n) {
    std::vector<farm::RGBA> front(n), back(n), expected(n);
    for (size_t i = 0; i < n; ++i) {
      const float a = u(rng), b = u(rng);
      front[i] = {a * u(rng), a * u(rng), a * u(rng), a};
      back[i] = {b * u(rng), b * u(rng), b * u(rng), b};
      expected[i] = farm::over(front[i], back[i]);
    }
    overRow(front.data(), back.data(), n);
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 4; ++c) ASSERT_EQ(bitsOf((&front[i].r)[c]), bitsOf((&expected[i].r)[c]));
  }
}
