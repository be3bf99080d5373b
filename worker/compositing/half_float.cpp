#include "worker/compositing/half_float.h"

#include <cstring>

namespace worker {

namespace {

uint32_t bitsOf(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

float floatOf(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// value >> shift, rounded to nearest, ties to even.
uint32_t shiftRoundEven(uint32_t value, int shift) {
  const uint32_t q = value >> shift;
  const uint32_t rest = value & ((1u << shift) - 1);
  const uint32_t halfway = 1u << (shift - 1);
  return (rest > halfway || (rest == halfway && (q & 1))) ? q + 1 : q;
}

}  // namespace

uint16_t floatToHalf(float value) {
  const uint32_t x = bitsOf(value);
  const uint16_t sign = uint16_t((x >> 16) & 0x8000);
  const uint32_t a = x & 0x7fffffff;
  if (a >= 0x7f800000) {  // Inf stays Inf; NaN keeps its top payload bits and stays NaN (quiet bit)
    return a == 0x7f800000 ? uint16_t(sign | 0x7c00) : uint16_t(sign | 0x7e00 | ((a >> 13) & 0x3ff));
  }
  if (a >= 0x477ff000) return uint16_t(sign | 0x7c00);  // >= 65520 rounds past 65504: Inf
  if (a >= 0x38800000) {                                // normal half (>= 2^-14)
    // Rebias the exponent (127 -> 15) and round 23 mantissa bits to 10; a
    // carry out of the mantissa correctly bumps the exponent.
    return uint16_t(sign | shiftRoundEven(a - 0x38000000, 13));
  }
  if (a < 0x33000000) return sign;  // <= 2^-25 (the tie rounds to even zero)
  // Subnormal half: units of 2^-24. a = m * 2^(e - 150) with the hidden bit.
  const int e = int(a >> 23);
  const uint32_t m = (a & 0x7fffff) | 0x800000;
  return uint16_t(sign | shiftRoundEven(m, 126 - e));
}

float halfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000) << 16;
  const uint32_t e = (h >> 10) & 0x1f;
  const uint32_t m = h & 0x3ff;
  if (e == 0) {
    const float mag = float(m) * 5.9604644775390625e-8f;  // m * 2^-24, exact
    return floatOf(sign | bitsOf(mag));
  }
  // A NaN comes back quiet, as conversions in hardware (F16C) return it.
  if (e == 31) return floatOf(sign | 0x7f800000 | (m << 13) | (m ? 0x400000u : 0u));
  return floatOf(sign | ((e + 112) << 23) | (m << 13));
}

}  // namespace worker
