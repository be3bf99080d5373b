// What the packet marcher's loads cost on this CPU, per 16-lane step with
// AVX-512 (the dispatched path on the project's Zen 4 machine), each alone in
// a loop: the trilinear corners as eight 64-bit pair gathers (what the
// marcher does) against the same pairs from scalar loads, and the point
// classification's four channel tables as eight pair gathers (what the
// marcher does) against one interleaved table read with a 32-byte load per
// lane and a transpose. Issue 10 asks for 100 M samples/s per thread, about
// 130 ns per step: this shows how much of a step the gathers take alone.
// (The interleaved table, tried in the marcher, changed nothing measurable:
// docs/benchmarks/history/renderer.md, "Software pipelining".)
#include <immintrin.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

namespace {

#define AVX512 __attribute__((target("avx512f,avx512dq,avx512vl,avx2")))

using Clock = std::chrono::steady_clock;

// The first of each pair: lanes 0..15 in order from two vectors of eight pairs.
AVX512 inline __m512 firsts(__m512d a, __m512d b) {
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  return _mm512_permutex2var_ps(_mm512_castpd_ps(a), even, _mm512_castpd_ps(b));
}
// Lane 0 of the sum (what keeps the work from being optimised away).
AVX512 inline float lane0(__m512 v) { return _mm_cvtss_f32(_mm512_castps512_ps128(v)); }

// Eight corners of a 9^3 padded brick cell per lane, as pairs (x, x + 1) of four rows.
constexpr int kRows[4] = {0, 9, 81, 90};

AVX512 __attribute__((noinline)) float cornersByGathers(const float* pool, const int32_t* cells, int steps) {
  __m512 acc = _mm512_setzero_ps();
  for (int k = 0; k < steps; ++k) {
    const __m512i i = _mm512_loadu_si512(cells + 16 * (k & 1023));
    for (int r : kRows) {
      const __m512d a = _mm512_i32gather_pd(_mm512_castsi512_si256(i), pool + r, 4);
      const __m512d b = _mm512_i32gather_pd(_mm512_extracti64x4_epi64(i, 1), pool + r, 4);
      acc = _mm512_add_ps(acc, firsts(a, b));
    }
  }
  return lane0(acc);
}

AVX512 inline __m512d eightPairs(const float* q, const int32_t* at) {
  const auto pair = [&](int l) { return reinterpret_cast<const double*>(q + at[l]); };
  const __m128d x0 = _mm_loadh_pd(_mm_load_sd(pair(0)), pair(1)), x1 = _mm_loadh_pd(_mm_load_sd(pair(2)), pair(3));
  const __m128d x2 = _mm_loadh_pd(_mm_load_sd(pair(4)), pair(5)), x3 = _mm_loadh_pd(_mm_load_sd(pair(6)), pair(7));
  const __m256d y0 = _mm256_insertf128_pd(_mm256_castpd128_pd256(x0), x1, 1);
  const __m256d y1 = _mm256_insertf128_pd(_mm256_castpd128_pd256(x2), x3, 1);
  return _mm512_insertf64x4(_mm512_castpd256_pd512(y0), y1, 1);
}

AVX512 __attribute__((noinline)) float cornersByLoads(const float* pool, const int32_t* cells, int steps) {
  __m512 acc = _mm512_setzero_ps();
  for (int k = 0; k < steps; ++k) {
    alignas(64) int32_t at[16];
    _mm512_store_si512(at, _mm512_loadu_si512(cells + 16 * (k & 1023)));
    for (int r : kRows) {
      const __m512d a = eightPairs(pool + r, at), b = eightPairs(pool + r, at + 8);
      acc = _mm512_add_ps(acc, firsts(a, b));
    }
  }
  return lane0(acc);
}

AVX512 __attribute__((noinline)) float tablesByGathers(const float* const* tables, const int32_t* entries, int steps) {
  __m512 acc = _mm512_setzero_ps();
  for (int k = 0; k < steps; ++k) {
    const __m512i i = _mm512_loadu_si512(entries + 16 * (k & 1023));
    for (int c = 0; c < 4; ++c) {
      const __m512d a = _mm512_i32gather_pd(_mm512_castsi512_si256(i), tables[c], 4);
      const __m512d b = _mm512_i32gather_pd(_mm512_extracti64x4_epi64(i, 1), tables[c], 4);
      acc = _mm512_add_ps(acc, firsts(a, b));
    }
  }
  return lane0(acc);
}

AVX512 __attribute__((noinline)) float tablesByTranspose(const float* rgba, const int32_t* entries, int steps) {
  const __m512i lo = _mm512_setr_epi32(0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
  const __m512i hi = _mm512_setr_epi32(4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
  __m512 acc = _mm512_setzero_ps();
  for (int k = 0; k < steps; ++k) {
    alignas(64) int32_t at[16];
    _mm512_store_si512(at, _mm512_slli_epi32(_mm512_loadu_si512(entries + 16 * (k & 1023)), 2));
    __m512 z[8], t[8], q[8];
    for (int l = 0; l < 8; ++l)
      z[l] = _mm512_insertf32x8(_mm512_castps256_ps512(_mm256_loadu_ps(rgba + at[l])), _mm256_loadu_ps(rgba + at[l + 8]), 1);
    for (int r = 0; r < 8; r += 2) t[r] = _mm512_unpacklo_ps(z[r], z[r + 1]), t[r + 1] = _mm512_unpackhi_ps(z[r], z[r + 1]);
    for (int r = 0; r < 8; r += 4) {
      q[r] = _mm512_shuffle_ps(t[r], t[r + 2], _MM_SHUFFLE(1, 0, 1, 0));
      q[r + 1] = _mm512_shuffle_ps(t[r], t[r + 2], _MM_SHUFFLE(3, 2, 3, 2));
      q[r + 2] = _mm512_shuffle_ps(t[r + 1], t[r + 3], _MM_SHUFFLE(1, 0, 1, 0));
      q[r + 3] = _mm512_shuffle_ps(t[r + 1], t[r + 3], _MM_SHUFFLE(3, 2, 3, 2));
    }
    for (int c = 0; c < 4; ++c)
      acc = _mm512_add_ps(acc, _mm512_add_ps(_mm512_permutex2var_ps(q[c], lo, q[c + 4]), _mm512_permutex2var_ps(q[c], hi, q[c + 4])));
  }
  return lane0(acc);
}

template <class F>
double nsPerStep(int steps, int repeats, F&& run) {
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    volatile float sink = run();
    (void)sink;
    best = std::min(best, std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / steps);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Cost of the packet marcher's gathers on this CPU (AVX-512), ns per 16-lane step"};
  int steps = 2'000'000, repeats = 5;
  app.add_option("--steps", steps, "steps per measurement")->check(CLI::Range(1000, 100'000'000));
  app.add_option("--repeats", repeats, "measurements (the fastest is printed)")->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);
  if (!__builtin_cpu_supports("avx512f") || !__builtin_cpu_supports("avx512dq") || !__builtin_cpu_supports("avx512vl")) {
    std::printf("this CPU has no AVX-512: nothing to measure (the marcher dispatches to AVX2 or SSE4 here)\n");
    return 0;
  }
  std::mt19937 rng(7);
  // A brick pool of 2048 padded bricks (6 MB: beyond L2, as a volume's is) and cells inside them.
  constexpr int kPadded = 9 * 9 * 9;
  std::vector<float> pool(size_t(2048) * kPadded + 128);
  for (float& v : pool) v = float(rng() % 1000) / 1000.0f;
  std::vector<int32_t> cells(16 * 1024);
  for (size_t p = 0; p < cells.size(); p += 16) {
    // A packet's lanes are neighbours: one brick, nearby cells.
    const int brick = int(rng() % 2048), x = int(rng() % 6), y = int(rng() % 6), z = int(rng() % 6);
    for (int l = 0; l < 16; ++l)
      cells[p + size_t(l)] = brick * kPadded + (z + (l >> 3)) * 81 + (y + ((l >> 2) & 1)) * 9 + x + (l & 3) / 2;
  }
  // A 4096-entry classification: four channel tables and the interleaved one.
  constexpr int kEntries = 4096;
  std::vector<float> channel[4], rgba(4 * size_t(kEntries));
  for (int c = 0; c < 4; ++c) {
    channel[c].resize(kEntries);
    for (int i = 0; i < kEntries; ++i) rgba[4 * size_t(i) + size_t(c)] = channel[c][size_t(i)] = float(rng() % 1000);
  }
  const float* tables[4] = {channel[0].data(), channel[1].data(), channel[2].data(), channel[3].data()};
  std::vector<int32_t> entries(16 * 1024);
  for (int32_t& e : entries) e = int32_t(rng() % (kEntries - 1));

  std::printf("ns per 16-lane step (fastest of %d runs of %d steps)\n", repeats, steps);
  std::printf("  %-44s %8s\n", "what", "ns/step");
  const auto row = [&](const char* what, double ns) { std::printf("  %-44s %8.1f\n", what, ns); };
  row("trilinear corners: 8 pair gathers", nsPerStep(steps, repeats, [&] { return cornersByGathers(pool.data(), cells.data(), steps); }));
  row("trilinear corners: 64 scalar pair loads", nsPerStep(steps, repeats, [&] { return cornersByLoads(pool.data(), cells.data(), steps); }));
  row("classification: 4 tables, 8 pair gathers", nsPerStep(steps, repeats, [&] { return tablesByGathers(tables, entries.data(), steps); }));
  row("classification: rgba, 16 loads + transpose", nsPerStep(steps, repeats, [&] { return tablesByTranspose(rgba.data(), entries.data(), steps); }));
  return 0;
}
