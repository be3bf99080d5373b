// The inner loops of compositing, one image row at a time: "over" into a row,
// and float16 <-> float32 conversion of rows. The default build targets
// baseline x86-64, so "over" uses SSE2 (every x86-64 has it: one RGBA pixel
// per instruction) or AVX (two) and the float16 rows F16C, picked at run time
// where the CPU has them. Results equal the scalar reference exactly:
// the same operations in the same order (no FMA), and F16C rounds to nearest
// even like floatToHalf (half_float.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "farm/image/image.h"

namespace worker {

// dst[i] = over(dst[i], src[i]) for i < n: dst in front, src behind.
void overRow(farm::RGBA* dst, const farm::RGBA* src, size_t n);

// n transparent pixels.
inline void clearRow(farm::RGBA* dst, size_t n) { std::fill_n(dst, n, farm::RGBA{}); }

// n RGBA pixels = 4n channels.
void halfRowToFloat(const uint16_t* src, farm::RGBA* dst, size_t n);
void floatRowToHalf(const farm::RGBA* src, uint16_t* dst, size_t n);

// The scalar references of the two conversions (always available; tests
// compare the dispatched rows against them).
void halfRowToFloatScalar(const uint16_t* src, farm::RGBA* dst, size_t n);
void floatRowToHalfScalar(const farm::RGBA* src, uint16_t* dst, size_t n);

// "f16c" when the rows above use the CPU's F16C instructions, else "scalar".
const char* halfRowPath();

}  // namespace worker
