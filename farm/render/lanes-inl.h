// What the inner loop needs of a SIMD width, for every width the same way: N
// lanes of float (one ray each), their doubles in kHalves halves, lane bits
// and masks, and gathers. The loop and the model (marcher_model-inl.h) are
// written over this once; N = 1 (Lanes<CappedTag<float, 1>>: one lane of
// SSE4's registers, or of the build's static target, Highway's HWY_SCALAR with
// GCC 12.2, on a CPU without SSE4) is the scalar reference, N = 4, 8, 16 the
// packets on SSE4, AVX2, AVX3.
//
// Gathers go through gather() here: on AVX2/AVX3 the masked forms with an
// explicit zero source, which GCC 12 compiles without the self-initialised
// _mm*_undefined_*() of its unmasked ones (quiet_intrinsics.h has the rest).
#if defined(FARM_RENDER_LANES_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef FARM_RENDER_LANES_INL_H_
#undef FARM_RENDER_LANES_INL_H_
#else
#define FARM_RENDER_LANES_INL_H_
#endif

#include <cstdint>
#include <type_traits>

#include "hwy/highway.h"

HWY_BEFORE_NAMESPACE();
namespace farm {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

template <class DF>
struct Lanes {
  static constexpr size_t N = hn::MaxLanes(DF());
  static_assert(N == 1 || (N >= 4 && N <= 16), "1 (the scalar reference) or 4 to 16 lanes");
  // Doubles (transmittance, opacity) in halves of N / 2 lanes; one half of one lane at width 1.
  static constexpr size_t kHalves = N == 1 ? 1 : 2;
  static constexpr size_t NH = N / kHalves;
  static constexpr uint32_t kAll = (1u << N) - 1;
  static constexpr uint32_t kHalfBits = (1u << NH) - 1;

  using VF = hn::Vec<DF>;
  using DI = hn::RebindToSigned<DF>;
  using VI = hn::Vec<DI>;
  using MF = hn::Mask<DF>;
  using DH = std::conditional_t<N == 1, DF, hn::Half<DF>>;
  using DD = hn::Rebind<double, DH>;
  using VD = hn::Vec<DD>;
  using MD = hn::Mask<DD>;
  using DL = hn::Rebind<int64_t, DH>;
  using VL = hn::Vec<DL>;
  using DIH = hn::Rebind<int32_t, DH>;
  // A double per lane, in halves.
  struct Doubles {
    VD h[kHalves];
  };

  // Lane bits <-> vector masks, in registers (Highway's StoreMaskBits and
  // LoadMaskBits go through memory, which stalls store forwarding here).
  template <class D>
  static HWY_INLINE uint32_t bitsOf(D d, hn::Mask<D> m) {
    if constexpr (hn::MaxLanes(D()) == 1) {
      return hn::AllFalse(d, m) ? 0u : 1u;
    } else {
#if HWY_TARGET <= HWY_AVX3
      (void)d;
      return uint32_t(m.raw) & ((1u << hn::MaxLanes(d)) - 1);
#elif HWY_TARGET != HWY_SCALAR
      (void)d;
      return uint32_t(hn::detail::BitsFromMask(m));
#endif
    }
  }
  template <class D>
  static HWY_INLINE hn::Mask<D> maskOf(D d, uint32_t bits) {
    if constexpr (hn::MaxLanes(D()) == 1) {
      return hn::FirstN(d, bits & 1u);
    } else {
#if HWY_TARGET <= HWY_AVX3
      (void)d;
      return hn::Mask<D>{static_cast<decltype(hn::Mask<D>().raw)>(bits)};
#elif HWY_TARGET == HWY_AVX2
      if constexpr (hn::MaxLanes(D()) * sizeof(hn::TFromD<D>) == 32) return hn::detail::LoadMaskBits256(d, bits);
      else return hn::detail::LoadMaskBits(d, bits);
#elif HWY_TARGET != HWY_SCALAR
      return hn::detail::LoadMaskBits(d, bits);
#endif
    }
  }
  static HWY_INLINE MD halfMask(size_t h, uint32_t bits) { return maskOf(DD(), (bits >> (h * NH)) & kHalfBits); }
  static HWY_INLINE uint32_t halfBits(size_t h, MD m) { return bitsOf(DD(), m) << (h * NH); }

  // Float lanes <-> their halves in double.
  static HWY_INLINE VD half(size_t h, VF v) {
#if HWY_TARGET == HWY_SCALAR  // one lane only
    (void)h;
    return hn::PromoteTo(DD(), v);
#else
    if constexpr (N == 1) {
      (void)h;
      return hn::PromoteTo(DD(), v);
    } else {
      return h == 0 ? hn::PromoteTo(DD(), hn::LowerHalf(DH(), v)) : hn::PromoteTo(DD(), hn::UpperHalf(DH(), v));
    }
#endif
  }
  static HWY_INLINE Doubles toDoubles(VF v) {
    Doubles d;
    for (size_t h = 0; h < kHalves; ++h) d.h[h] = half(h, v);
    return d;
  }
  static HWY_INLINE VF toFloats(const Doubles& d) {
#if HWY_TARGET == HWY_SCALAR  // one lane only
    return hn::DemoteTo(DF(), d.h[0]);
#else
    if constexpr (N == 1) return hn::DemoteTo(DF(), d.h[0]);
    else return hn::Combine(DF(), hn::DemoteTo(DH(), d.h[1]), hn::DemoteTo(DH(), d.h[0]));
#endif
  }
  static HWY_INLINE Doubles loadDoubles(const double* p) {
    Doubles d;
    for (size_t h = 0; h < kHalves; ++h) d.h[h] = hn::Load(DD(), p + h * NH);
    return d;
  }
  static HWY_INLINE void storeDoubles(const Doubles& d, double* p) {
    for (size_t h = 0; h < kHalves; ++h) hn::Store(d.h[h], DD(), p + h * NH);
  }
  // Rounds double lanes to float values (kept in double).
  static HWY_INLINE VD toFloatValues(VD v) { return hn::PromoteTo(DD(), hn::DemoteTo(DH(), v)); }

  // --- gathers ---------------------------------------------------------------

  // At width 1 a gather is one load (Highway's GatherIndex of one lane goes
  // through memory on SSE4).
  static HWY_INLINE VF gather(const float* p, VI i) {
    if constexpr (N == 1) return hn::Set(DF(), p[hn::GetLane(i)]);
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
    if constexpr (N == 16) return VF{_mm512_mask_i32gather_ps(_mm512_setzero_ps(), __mmask16(0xFFFF), i.raw, p, 4)};
#elif HWY_TARGET == HWY_AVX2
    if constexpr (N == 8) {
      const __m256 all = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
      return VF{_mm256_mask_i32gather_ps(_mm256_setzero_ps(), p, i.raw, all, 4)};
    }
#endif
    return hn::GatherIndex(DF(), p, i);
  }
  // `lanes`: only those load (the others read 0) where the gather is masked
  // (AVX2, AVX3); elsewhere every lane loads.
  static HWY_INLINE VI gather(const int32_t* p, VI i, uint32_t lanes = kAll) {
    (void)lanes;
    if constexpr (N == 1) return hn::Set(DI(), p[hn::GetLane(i)]);
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
    if constexpr (N == 16)
      return VI{_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), __mmask16(lanes), i.raw, p, 4)};
#elif HWY_TARGET == HWY_AVX2
    if constexpr (N == 8)
      return VI{_mm256_mask_i32gather_epi32(_mm256_setzero_si256(), reinterpret_cast<const int*>(p), i.raw,
                                            lanes == kAll ? _mm256_set1_epi32(-1) : maskOf(DI(), lanes).raw, 4)};
#endif
    return hn::GatherIndex(DI(), p, i);
  }
  // Doubles at 64-bit indices (one half of the lanes).
  static HWY_INLINE VD gather(const double* p, VL i) {
    if constexpr (N == 1) return hn::Set(DD(), p[hn::GetLane(i)]);
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
    if constexpr (NH == 8) return VD{_mm512_mask_i64gather_pd(_mm512_setzero_pd(), __mmask8(0xFF), i.raw, p, 8)};
#elif HWY_TARGET == HWY_AVX2
    if constexpr (NH == 4) {
      const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
      return VD{_mm256_mask_i64gather_pd(_mm256_setzero_pd(), p, i.raw, all, 8)};
    }
#endif
    return hn::GatherIndex(DD(), p, i);
  }

  // (p[i], p[i + 1]) for every lane: one 64-bit load per lane where the
  // instruction set has 64-bit gathers with 32-bit indices (half the loads of
  // two 32-bit gathers).
  // `lanes`: only those lanes load (the others read 0) where the gather is
  // masked (AVX2, AVX3: a masked-off lane costs the gather almost nothing);
  // elsewhere every lane loads, so every lane's index stays inside the pool.
  static HWY_INLINE void gatherPair(const float* p, VI i, VF& first, VF& second, uint32_t lanes = kAll) {
    (void)lanes;
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
    if constexpr (N == 16) {
      const __m512d a =
          _mm512_mask_i32gather_pd(_mm512_setzero_pd(), __mmask8(lanes & 0xFF), _mm512_castsi512_si256(i.raw), p, 4);
      const __m512d b =
          _mm512_mask_i32gather_pd(_mm512_setzero_pd(), __mmask8(lanes >> 8), _mm512_extracti64x4_epi64(i.raw, 1), p, 4);
      const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
      const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
      first = VF{_mm512_permutex2var_ps(_mm512_castpd_ps(a), even, _mm512_castpd_ps(b))};
      second = VF{_mm512_permutex2var_ps(_mm512_castpd_ps(a), odd, _mm512_castpd_ps(b))};
      return;
    }
#elif HWY_TARGET == HWY_AVX2
    if constexpr (N == 8) {
      const double* q = reinterpret_cast<const double*>(p);
      // The lanes' bits as 64-bit masks, four lanes a half.
      const __m256i bit = _mm256_setr_epi64x(1, 2, 4, 8);
      const auto maskOf4 = [&](uint32_t b4) {
        return _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x(b4), bit), bit));
      };
      const __m256d lo = lanes == kAll ? _mm256_castsi256_pd(_mm256_set1_epi64x(-1)) : maskOf4(lanes & 15);
      const __m256d hi = lanes == kAll ? lo : maskOf4(lanes >> 4);
      const __m256 a = _mm256_castpd_ps(_mm256_mask_i32gather_pd(_mm256_setzero_pd(), q, _mm256_castsi256_si128(i.raw), lo, 4));
      const __m256 b =
          _mm256_castpd_ps(_mm256_mask_i32gather_pd(_mm256_setzero_pd(), q, _mm256_extracti128_si256(i.raw, 1), hi, 4));
      // [f0 s0 f1 s1 | f2 s2 f3 s3], [f4 s4 f5 s5 | f6 s6 f7 s7] -> [f0 f1 f4 f5 | f2 f3 f6 f7] -> in order.
      const __m256 e = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)), o = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1));
      first = VF{_mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(e), _MM_SHUFFLE(3, 1, 2, 0)))};
      second = VF{_mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(o), _MM_SHUFFLE(3, 1, 2, 0)))};
      return;
    }
#endif
    first = gather(p, i);
    second = gather(p + 1, i);
  }

  // The lanes of `bits`, lowest first: for (l : lanesOf(bits)).
  static HWY_INLINE size_t lowestLane(uint32_t bits) { return size_t(hwy::Num0BitsBelowLS1Bit_Nonzero32(bits)); }
  static HWY_INLINE uint64_t count(uint32_t bits) { return uint64_t(hwy::PopCount(bits)); }
};

// One axis of a ray's slab test in vectors, for lanes with their own origin
// o, direction d (inv: 1 / d, 0 where d is 0) and slab [lo, hi]: t0 = max(t0,
// ta), t1 = min(t1, tb) as std::max and std::min pick them; a lane parallel
// to the slab and outside it misses (march::clipRay, operation for operation).
template <class DF>
HWY_INLINE void clipAxis(hn::Vec<DF> o, hn::Vec<DF> d, hn::Vec<DF> inv, hn::Vec<DF> lo, hn::Vec<DF> hi,
                         hn::Vec<DF>& t0, hn::Vec<DF>& t1, hn::Mask<DF>& miss) {
  const DF df;
  const hn::Mask<DF> flat = d == hn::Zero(df);
  miss = hn::Or(miss, hn::And(flat, hn::Or(o < lo, o > hi)));
  const hn::Vec<DF> ta = hn::Mul(hn::Sub(lo, o), inv), tb = hn::Mul(hn::Sub(hi, o), inv);
  const hn::Mask<DF> swap = ta > tb;
  const hn::Vec<DF> nearT = hn::IfThenElse(swap, tb, ta), farT = hn::IfThenElse(swap, ta, tb);
  t0 = hn::IfThenElse(hn::AndNot(flat, t0 < nearT), nearT, t0);
  t1 = hn::IfThenElse(hn::AndNot(flat, farT < t1), farT, t1);
}

}  // namespace HWY_NAMESPACE
}  // namespace farm
HWY_AFTER_NAMESPACE();

#endif  // FARM_RENDER_LANES_INL_H_
