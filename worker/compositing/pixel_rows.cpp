#include "worker/compositing/pixel_rows.h"

#include <cstring>

#include "worker/compositing/half_float.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define VOLFARM_X86 1
#endif

namespace worker {

using farm::RGBA;

static_assert(sizeof(RGBA) == 4 * sizeof(float), "RGBA is four packed floats");

static void overRowBaseline(RGBA* dst, const RGBA* src, size_t n) {
#if defined(__SSE2__)
  const __m128 one = _mm_set1_ps(1.0f);
  for (size_t i = 0; i < n; ++i) {
    const __m128 d = _mm_loadu_ps(&dst[i].r);
    const __m128 s = _mm_loadu_ps(&src[i].r);
    const __m128 t = _mm_sub_ps(one, _mm_shuffle_ps(d, d, _MM_SHUFFLE(3, 3, 3, 3)));
    _mm_storeu_ps(&dst[i].r, _mm_add_ps(d, _mm_mul_ps(t, s)));
  }
#else
  for (size_t i = 0; i < n; ++i) dst[i] = farm::over(dst[i], src[i]);
#endif
}

void halfRowToFloatScalar(const uint16_t* src, RGBA* dst, size_t n) {
  for (size_t i = 0; i < n; ++i, src += 4)
    dst[i] = {halfToFloat(src[0]), halfToFloat(src[1]), halfToFloat(src[2]), halfToFloat(src[3])};
}

void floatRowToHalfScalar(const RGBA* src, uint16_t* dst, size_t n) {
  for (size_t i = 0; i < n; ++i, dst += 4) {
    dst[0] = floatToHalf(src[i].r);
    dst[1] = floatToHalf(src[i].g);
    dst[2] = floatToHalf(src[i].b);
    dst[3] = floatToHalf(src[i].a);
  }
}

namespace {

#if defined(VOLFARM_X86)
// Compiled for F16C only here, called only when the CPU has it: the rest of
// the build stays baseline x86-64.
__attribute__((target("avx,f16c"))) void halfRowToFloatF16C(const uint16_t* src, RGBA* dst, size_t n) {
  size_t i = 0;
  for (; i + 2 <= n; i += 2) {  // two pixels = 8 halves per instruction
    const __m128i h = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + 4 * i));
    _mm256_storeu_ps(&dst[i].r, _mm256_cvtph_ps(h));
  }
  if (i < n) halfRowToFloatScalar(src + 4 * i, dst + i, n - i);
}

__attribute__((target("avx,f16c"))) void floatRowToHalfF16C(const RGBA* src, uint16_t* dst, size_t n) {
  size_t i = 0;
  for (; i + 2 <= n; i += 2) {
    const __m128i h = _mm256_cvtps_ph(_mm256_loadu_ps(&src[i].r), _MM_FROUND_TO_NEAREST_INT);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + 4 * i), h);
  }
  if (i < n) floatRowToHalfScalar(src + i, dst + 4 * i, n - i);
}

// Two pixels per instruction (AVX without FMA: the same multiply, then add,
// as the scalar over); ~1.25x the SSE2 loop on an L3-sized row set.
__attribute__((target("avx"))) void overRowAVX(RGBA* dst, const RGBA* src, size_t n) {
  const __m256 one = _mm256_set1_ps(1.0f);
  size_t i = 0;
  for (; i + 2 <= n; i += 2) {
    const __m256 d = _mm256_loadu_ps(&dst[i].r);
    const __m256 s = _mm256_loadu_ps(&src[i].r);
    const __m256 t = _mm256_sub_ps(one, _mm256_permute_ps(d, _MM_SHUFFLE(3, 3, 3, 3)));
    _mm256_storeu_ps(&dst[i].r, _mm256_add_ps(d, _mm256_mul_ps(t, s)));
  }
  if (i < n) overRowBaseline(dst + i, src + i, n - i);
}

bool cpuHasF16C() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx") && __builtin_cpu_supports("f16c");
}
#endif

struct RowKernels {
  void (*toFloat)(const uint16_t*, RGBA*, size_t) = halfRowToFloatScalar;
  void (*toHalf)(const RGBA*, uint16_t*, size_t) = floatRowToHalfScalar;
  const char* path = "scalar";
  void (*over)(RGBA*, const RGBA*, size_t) = overRowBaseline;
};

const RowKernels& rowKernels() {
  static const RowKernels rows = [] {
    RowKernels r;
#if defined(VOLFARM_X86)
    if (cpuHasF16C()) r = {halfRowToFloatF16C, floatRowToHalfF16C, "f16c", overRowAVX};
#endif
    return r;
  }();
  return rows;
}

}  // namespace

void overRow(RGBA* dst, const RGBA* src, size_t n) { rowKernels().over(dst, src, n); }
void halfRowToFloat(const uint16_t* src, RGBA* dst, size_t n) { rowKernels().toFloat(src, dst, n); }
void floatRowToHalf(const RGBA* src, uint16_t* dst, size_t n) { rowKernels().toHalf(src, dst, n); }
const char* halfRowPath() { return rowKernels().path; }

}  // namespace worker
