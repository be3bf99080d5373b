// The packet marcher: the scalar marcher's loop (marcher.h) for N rays at
// once, one ray per SIMD lane (8 or 16 coherent rays of a tile). Compiled once
// per instruction set: raycaster_simd.cpp includes it through
// hwy/foreach_target.h (docs/rendering.md, "SIMD packets").
//
// Every lane follows the scalar loop step for step: the same pieces of the
// global ray grid, positions and trilinear weights computed with the same
// float operations in the same order (no FMA: the translation unit is built
// with -ffp-contract=off), the same bricks entered and transparent ones
// jumped over (enterBricks, from a per-frame brick table), the same table
// entries, the same compositing (colour in float, transmittance in double, as
// ColorModel::Ray). Only the piece after a jump, which the scalar loop
// re-examines in a step of its own, is re-examined inside the jump (the same
// pieces, one step fewer). Only two things round differently: vector expm1
// (pre-integration's opacity) and pow (shading) replace libm's, and the
// pieces cut by an interval's ends are classified by the scalar
// classification itself, so they are the reference's.
//
// The loop is software-pipelined: each step samples its pieces, then
// classifies and composites the pieces the step before sampled, so that the
// gathers of the one overlap the arithmetic of the other (the CPU's window
// does not reach across a whole step). A lane whose ray terminates drops the
// piece it has just sampled, uncounted; one past its interval's last piece
// stays until that piece is composited. Each lane still adds its pieces in
// order, so the images are the same.
//
// A lane marches one interval [a, b] of its ray at a time; its accumulators
// persist across intervals and calls, so a caller can march several intervals
// per ray (clip planes) and composite between them (surface hits).
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "farm/render/camera.h"
#include "farm/render/marcher.h"
#include "farm/render/packet_tables.h"

#if defined(FARM_RENDER_PACKET_MARCHER_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef FARM_RENDER_PACKET_MARCHER_INL_H_
#undef FARM_RENDER_PACKET_MARCHER_INL_H_
#else
#define FARM_RENDER_PACKET_MARCHER_INL_H_
#endif

#include "hwy/contrib/math/math-inl.h"
#include "hwy/highway.h"

// Highway's scalar fallbacks get no packets: without SSE4 the scalar
// reference renders (raycaster_simd.cpp).
#if HWY_TARGET != HWY_SCALAR && HWY_TARGET != HWY_EMU128
HWY_BEFORE_NAMESPACE();
namespace farm {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// --- what the packet needs to know of the scalar types ---------------------

// One time step's voxels as vector code reads them: one base pointer and
// 32-bit offsets (raycaster_simd.cpp checks that the pool fits).
struct StepVoxels {
  const float* pool;   // brick id i at i * kPaddedVoxels (a background brick when nothing is stored)
  const int32_t* ids;  // brick cell -> id, x fastest
  float background;
  static StepVoxels of(const BrickVolume& v) {
    alignas(64) static const float kNothingStored[kPaddedVoxels] = {};
    return {v.pool() ? v.pool() : kNothingStored, v.brickIds(), v.info().background};
  }
};

// One axis of march::clipRay in vectors, for lanes with their own origin o,
// direction d (inv: 1 / d, 0 where d is 0) and slab [lo, hi]: t0 = max(t0,
// ta), t1 = min(t1, tb) as std::max and std::min pick them; a lane parallel
// to the slab and outside it misses.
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

template <class Access>
struct AccessOf;
template <class S>
struct AccessOf<OneStep<S>> {
  static constexpr int kSteps = 1;
  static constexpr bool kNearest = std::is_same<S, NearestSampler>::value;
  static void steps(const OneStep<S>& a, StepVoxels* out, float& w) {
    out[0] = StepVoxels::of(*a.s.v);
    w = 0;
  }
};
template <class S>
struct AccessOf<TwoSteps<S>> {
  static constexpr int kSteps = 2;
  static constexpr bool kNearest = std::is_same<S, NearestSampler>::value;
  static void steps(const TwoSteps<S>& a, StepVoxels* out, float& w) {
    out[0] = StepVoxels::of(*a.a.v);
    out[1] = StepVoxels::of(*a.b.v);
    w = a.w;
  }
};

template <class Model>
struct ModelOf;
// Shadows are not vectorised: raycaster.cpp gives those frames to the scalar marcher.
template <class C, bool kS>
struct ModelOf<march::ColorModel<C, kS, false>> {
  static constexpr bool kMaps = false, kShade = kS, kLayers = false, kPre = C::kPreIntegrated;
};
template <class C, bool kL>
struct ModelOf<march::MapsModel<C, kL>> {
  static constexpr bool kMaps = true, kShade = false, kLayers = kL, kPre = C::kPreIntegrated;
};

// --- the packet ---------------------------------------------------------------

template <class DF, class Access, class Model>
class PacketMarcher {
 public:
  using Scalar = march::Marcher<Access, Model>;
  using Traits = AccessOf<Access>;
  using MT = ModelOf<Model>;
  static constexpr size_t N = hn::MaxLanes(DF());
  static constexpr size_t NH = N / 2;
  static constexpr int kSteps = Traits::kSteps;
  static constexpr int kMaps = MT::kMaps ? march::MapsModel<march::PointClassify, false>::kMaxMaps : 1;
  static_assert(N >= 4 && N <= 16, "4 to 16 lanes");

  PacketMarcher(const Scalar& m, const simd::PacketTables& tables) : m_(m), tables_(tables) {
    Traits::steps(m.vol, steps_, w_);
    const VolumeInfo& info = m.vol.info();
    gx_ = info.brickGrid().x;
    gy_ = info.brickGrid().y;
    dims_ = info.dims;
    if constexpr (MT::kMaps) maps_ = m.model.count;
    // Idle lanes still compute (their results are masked off): their state
    // must address inside the pool and the tables.
    for (size_t l = 0; l < N; ++l) {
      L_.bx[l] = L_.by[l] = L_.bz[l] = -1;
      for (int s = 0; s < kSteps; ++s) L_.base[s][l] = -1;
      resetAccumulators(l);
    }
  }

  uint32_t active() const { return active_; }
  uint32_t terminated() const { return terminated_; }

  // Starts lane l on the interval [a, b] of its ray (index space o + t d, t
  // world distance; [tg0, ..] the ray's span through the whole domain, which
  // fixes the grid), taking the pieces whose midpoints may lie in [ta, tb]:
  // Marcher::marchInterval for one lane. False when no piece is left.
  // `inv`: clipRay's reciprocals of d (0 where d is 0).
  bool startInterval(size_t l, Vec3f o, Vec3f d, Vec3f inv, Vec3f dirWorld, float tg0, float a, float b, float ta,
                     float tb) {
    const RayGrid grid(tg0, m_.s.dt);
    const int64_t ka = grid.firstSegment(a), kb = grid.lastSegment(a, b);
    const int64_t k0 = std::max(ka, grid.firstFrom(ta)), k1 = std::min(kb, grid.lastUpTo(tb));
    const uint32_t bit = 1u << l;
    active_ &= ~bit;
    terminated_ &= ~bit;
    if (k0 > k1) return false;
    L_.ox[l] = o.x, L_.oy[l] = o.y, L_.oz[l] = o.z;
    L_.dx[l] = d.x, L_.dy[l] = d.y, L_.dz[l] = d.z;
    L_.ix[l] = inv.x, L_.iy[l] = inv.y, L_.iz[l] = inv.z;
    L_.wx[l] = dirWorld.x, L_.wy[l] = dirWorld.y, L_.wz[l] = dirWorld.z;
    L_.t0[l] = tg0, L_.a[l] = a, L_.b[l] = b;
    L_.k[l] = int32_t(k0), L_.kEnd[l] = int32_t(k1), L_.ka[l] = int32_t(ka), L_.kb[l] = int32_t(kb);
    // A fresh brick cursor, as at the start of Marcher::marchRange.
    L_.bx[l] = L_.by[l] = L_.bz[l] = -1;
    for (int s = 0; s < kSteps; ++s) L_.base[s][l] = -1;
    transparent_ |= bit;
    L_.lastEnd[l] = -std::numeric_limits<float>::infinity();
    L_.lastValue[l] = 0;
    active_ |= bit;
    return true;
  }

  // Marches the active lanes until fewer than `minActive` are left (1: until
  // every lane is done). A lane leaves when its interval is done or its ray
  // has terminated (then its bit is in terminated()).
  void march(size_t minActive, RenderStats& st);

  // Accumulators of lane l into the scalar model's ray (a map ray: its
  // maps in use only, not all kMaxMaps), and back.
  void storeRay(size_t l, typename Model::Ray& r) const;
  void setRay(size_t l, const typename Model::Ray& r);
  void resetAccumulators(size_t l);

 private:
  using VF = hn::Vec<DF>;
  using DI = hn::RebindToSigned<DF>;
  using VI = hn::Vec<DI>;
  using DH = hn::Half<DF>;
  using DD = hn::Rebind<double, DH>;
  using VD = hn::Vec<DD>;
  using DL = hn::Rebind<int64_t, DH>;
  using VL = hn::Vec<DL>;
  using DIH = hn::Half<DI>;
  using MF = hn::Mask<DF>;
  using MD = hn::Mask<DD>;

  static constexpr uint32_t kAll = N >= 32 ? ~0u : (1u << N) - 1;
  static constexpr uint32_t kLowHalf = (1u << NH) - 1;

  // Lane bits <-> vector masks, in registers (Highway's StoreMaskBits and
  // LoadMaskBits go through memory, which stalls store forwarding here).
  template <class D>
  static HWY_INLINE uint32_t bitsOf(D d, hn::Mask<D> m) {
    (void)d;
#if HWY_TARGET <= HWY_AVX3
    return uint32_t(m.raw) & ((1u << hn::MaxLanes(d)) - 1);
#else
    return uint32_t(hn::detail::BitsFromMask(m));
#endif
  }
  template <class D>
  static HWY_INLINE hn::Mask<D> maskOf(D d, uint32_t bits) {
#if HWY_TARGET <= HWY_AVX3
    (void)d;
    return hn::Mask<D>{static_cast<decltype(hn::Mask<D>().raw)>(bits)};
#elif HWY_TARGET == HWY_AVX2
    if constexpr (hn::MaxLanes(D()) * sizeof(hn::TFromD<D>) == 32) return hn::detail::LoadMaskBits256(d, bits);
    else return hn::detail::LoadMaskBits(d, bits);
#else
    return hn::detail::LoadMaskBits(d, bits);
#endif
  }
  static HWY_INLINE MD lowMask(uint32_t bits) { return maskOf(DD(), bits & kLowHalf); }
  static HWY_INLINE MD highMask(uint32_t bits) { return maskOf(DD(), (bits >> NH) & kLowHalf); }
  static HWY_INLINE VD low(VF v) { return hn::PromoteTo(DD(), hn::LowerHalf(DH(), v)); }
  static HWY_INLINE VD high(VF v) { return hn::PromoteTo(DD(), hn::UpperHalf(DH(), v)); }
  static HWY_INLINE VF join(VD lo, VD hi) { return hn::Combine(DF(), hn::DemoteTo(DH(), hi), hn::DemoteTo(DH(), lo)); }

  // clampToVoxelCentres, one axis.
  static HWY_INLINE VF clampAxis(VF p, float hi) { return hn::Min(hn::Max(p, hn::Zero(DF())), hn::Set(DF(), hi)); }

  struct Cells {
    VI cx, cy, cz;
    VF fx, fy, fz;
  };

  // (p[i], p[i + 1]) for every lane: one 64-bit load per lane where the
  // instruction set has 64-bit gathers with 32-bit indices (half the loads of
  // two 32-bit gathers).
  static HWY_INLINE void gatherPair(const float* p, VI i, VF& first, VF& second) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
    if constexpr (N == 16) {
      const __m512d a = _mm512_i32gather_pd(_mm512_castsi512_si256(i.raw), p, 4);
      const __m512d b = _mm512_i32gather_pd(_mm512_extracti64x4_epi64(i.raw, 1), p, 4);
      const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
      const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
      first = VF{_mm512_permutex2var_ps(_mm512_castpd_ps(a), even, _mm512_castpd_ps(b))};
      second = VF{_mm512_permutex2var_ps(_mm512_castpd_ps(a), odd, _mm512_castpd_ps(b))};
      return;
    }
#elif HWY_TARGET == HWY_AVX2
    if constexpr (N == 8) {
      const double* q = reinterpret_cast<const double*>(p);
      const __m256 a = _mm256_castpd_ps(_mm256_i32gather_pd(q, _mm256_castsi256_si128(i.raw), 4));
      const __m256 b = _mm256_castpd_ps(_mm256_i32gather_pd(q, _mm256_extracti128_si256(i.raw, 1), 4));
      // [f0 s0 f1 s1 | f2 s2 f3 s3], [f4 s4 f5 s5 | f6 s6 f7 s7] -> [f0 f1 f4 f5 | f2 f3 f6 f7] -> in order.
      const __m256 e = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)), o = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1));
      first = VF{_mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(e), _MM_SHUFFLE(3, 1, 2, 0)))};
      second = VF{_mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(o), _MM_SHUFFLE(3, 1, 2, 0)))};
      return;
    }
#endif
    const DF df;
    first = hn::GatherIndex(df, p, i);
    second = hn::GatherIndex(df, p + 1, i);
  }

  // A cell of the padded brick at `base` (-1: a background brick): its
  // trilinear (or nearest) value. Every lane reads inside the pool whatever
  // it is doing (its last brick, or offset 0), so no load waits for a mask.
  HWY_INLINE VF cellValue(int step, VI base, const Cells& c) const {
    const DI di;
    const DF df;
    const StepVoxels& sv = steps_[step];
    const VF fx = c.fx, fy = c.fy, fz = c.fz;
    const VI seven = hn::Set(di, 7), nine = hn::Set(di, kPaddedSize);
    VI x = hn::And(c.cx, seven), y = hn::And(c.cy, seven), z = hn::And(c.cz, seven);
    const hn::Mask<DI> background = base < hn::Zero(di);
    const hn::Mask<DI> read = hn::Not(background);
    if constexpr (Traits::kNearest) {
      const VI one = hn::Set(di, 1);
      const VF halfV = hn::Set(df, 0.5f);
      x = hn::Add(x, hn::IfThenElseZero(hn::RebindMask(di, fx >= halfV), one));
      y = hn::Add(y, hn::IfThenElseZero(hn::RebindMask(di, fy >= halfV), one));
      z = hn::Add(z, hn::IfThenElseZero(hn::RebindMask(di, fz >= halfV), one));
      const VI idx = hn::IfThenElseZero(read, hn::Add(base, hn::Add(hn::Mul(hn::Add(hn::Mul(z, nine), y), nine), x)));
      return hn::IfThenElse(hn::RebindMask(df, background), hn::Set(df, sv.background), hn::GatherIndex(df, sv.pool, idx));
    } else {
      constexpr int sy = kPaddedSize, sz = kPaddedSize * kPaddedSize;
      const VI idx = hn::IfThenElseZero(read, hn::Add(base, hn::Add(hn::Mul(hn::Add(hn::Mul(z, nine), y), nine), x)));
      const float* p = sv.pool;
      VF c000, c100, c010, c110, c001, c101, c011, c111;
      gatherPair(p, idx, c000, c100);
      gatherPair(p + sy, idx, c010, c110);
      gatherPair(p + sz, idx, c001, c101);
      gatherPair(p + sz + sy, idx, c011, c111);
      // trilinearInBrick, operation for operation.
      const VF c00 = hn::Add(c000, hn::Mul(hn::Sub(c100, c000), fx));
      const VF c10 = hn::Add(c010, hn::Mul(hn::Sub(c110, c010), fx));
      const VF c01 = hn::Add(c001, hn::Mul(hn::Sub(c101, c001), fx));
      const VF c11 = hn::Add(c011, hn::Mul(hn::Sub(c111, c011), fx));
      const VF c0 = hn::Add(c00, hn::Mul(hn::Sub(c10, c00), fy));
      const VF c1 = hn::Add(c01, hn::Mul(hn::Sub(c11, c01), fy));
      const VF v = hn::Add(c0, hn::Mul(hn::Sub(c1, c0), fz));
      return hn::IfThenElse(hn::RebindMask(df, background), hn::Set(df, sv.background), v);
    }
  }

  // A blend of the steps' values, as TwoSteps::sample and ::anywhere do.
  HWY_INLINE VF blend(const VF* v) const {
    if constexpr (kSteps == 1) {
      return v[0];
    } else {
      const DF df;
      return hn::Add(hn::Mul(v[0], hn::Set(df, 1 - w_)), hn::Mul(v[1], hn::Set(df, w_)));
    }
  }

  // CellPoint::ofNonNegative of clamped positions.
  static HWY_INLINE Cells cellsOf(VF px, VF py, VF pz) {
    const DI di;
    const DF df;
    Cells c;
    c.cx = hn::ConvertTo(di, px), c.cy = hn::ConvertTo(di, py), c.cz = hn::ConvertTo(di, pz);
    c.fx = hn::Sub(px, hn::ConvertTo(df, c.cx));
    c.fy = hn::Sub(py, hn::ConvertTo(df, c.cy));
    c.fz = hn::Sub(pz, hn::ConvertTo(df, c.cz));
    return c;
  }

  // The value at clamped positions in any brick (Access::anywhere): the brick is looked up per lane.
  HWY_INLINE VF anywhere(VF px, VF py, VF pz) const {
    const DI di;
    const Vec3f hi = m_.s.centresHi;
    px = clampAxis(px, hi.x), py = clampAxis(py, hi.y), pz = clampAxis(pz, hi.z);
    const Cells c = cellsOf(px, py, pz);
    const VI cell = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::ShiftRight<3>(c.cz), hn::Set(di, gy_)), hn::ShiftRight<3>(c.cy)),
                              hn::Set(di, gx_)),
                      hn::ShiftRight<3>(c.cx));
    VF v[kSteps];
    for (int s = 0; s < kSteps; ++s) {
      const VI id = hn::GatherIndex(di, steps_[s].ids, cell);
      const VI base = hn::IfThenElse(id < hn::Zero(di), hn::Set(di, -1), hn::Mul(id, hn::Set(di, kPaddedVoxels)));
      v[s] = cellValue(s, base, c);
    }
    return blend(v);
  }

  HWY_INLINE VF normalise(VF v) const {
    const DF df;
    return hn::Mul(hn::Sub(v, hn::Set(df, m_.s.norm.lo)), hn::Set(df, m_.s.norm.invSpan));
  }
  // Marcher::valueAt: the normalised value at ray distance t.
  HWY_INLINE VF valueAt(VF ox, VF oy, VF oz, VF dx, VF dy, VF dz, VF t) const {
    VF px, py, pz;
    clampedAt(ox, oy, oz, dx, dy, dz, t, px, py, pz);
    return normalise(anywhere(px, py, pz));
  }
  // clampToVoxelCentres(o + d t): where a piece of the ray samples.
  HWY_INLINE void clampedAt(VF ox, VF oy, VF oz, VF dx, VF dy, VF dz, VF t, VF& px, VF& py, VF& pz) const {
    const Vec3f hi = m_.s.centresHi;
    px = clampAxis(hn::Add(ox, hn::Mul(dx, t)), hi.x);
    py = clampAxis(hn::Add(oy, hn::Mul(dy, t)), hi.y);
    pz = clampAxis(hn::Add(oz, hn::Mul(dz, t)), hi.z);
  }

  // --- classification ---------------------------------------------------------

  // A piece's colour and opacity: premultiplied colour (float, as StepSample)
  // and opacity (double, in two halves).
  struct Sample {
    VF r, g, b;
    VD alphaLo, alphaHi;
  };

  // Where a normalised value falls in a 4096-entry table (TransferTable::lookup's index and weight).
  struct Entry {
    VI i;   // entry, interpolated towards i + 1
    VF t;   // weight of i + 1
    MF ok;  // not empty space (and a lane asked for)
  };
  static HWY_INLINE Entry entryOf(VF x, MF mask) {
    const DF df;
    const DI di;
    const MF inRange = hn::And(x >= hn::Set(df, -TransferTable::kRangeSlack), x <= hn::Set(df, 1 + TransferTable::kRangeSlack));
    const VF one = hn::Set(df, 1.0f);
    const VF c = hn::IfThenElseZero(x > hn::Zero(df), hn::IfThenElse(x < one, x, one));  // NaN -> 0
    const VF f = hn::Mul(c, hn::Set(df, float(TransferTable::kEntries - 1)));
    Entry e;
    e.i = hn::Min(hn::ConvertTo(di, f), hn::Set(di, TransferTable::kEntries - 2));
    e.t = hn::Sub(f, hn::ConvertTo(df, e.i));
    e.ok = hn::And(mask, inRange);  // i is inside the table for every lane (NaN -> 0)
    return e;
  }

  // TransferTable::lookup for the lanes of e.ok (others 0); colours from the frame's tables.
  HWY_INLINE Sample lookup(const Entry& e) const {
    Sample s;
    const auto channel = [&](int c) {
      VF a, b;
      gatherPair(tables_.colour[c].data(), e.i, a, b);
      return hn::IfThenElseZero(e.ok, hn::Add(a, hn::Mul(hn::Sub(b, a), e.t)));
    };
    s.r = channel(0), s.g = channel(1), s.b = channel(2);
    lookupAlpha(tables_.alpha[0].data(), e, s.alphaLo, s.alphaHi);
    return s;
  }
  // The opacity of TransferTable::lookup (interpolated in float, then in
  // double), from the table's float values (`alpha`: PacketTables::alpha),
  // loaded as pairs (i, i + 1).
  static HWY_INLINE void lookupAlpha(const float* alpha, const Entry& e, VD& lo, VD& hi) {
    VF a0, a1;
    gatherPair(alpha, e.i, a0, a1);
    const VF a = hn::IfThenElseZero(e.ok, hn::Add(a0, hn::Mul(hn::Sub(a1, a0), e.t)));
    lo = low(a), hi = high(a);
  }

  // TransferTable::color (straight, for shading).
  HWY_INLINE void straightColor(VF x, MF mask, VF& r, VF& g, VF& b) const {
    const DF df;
    const DI di;
    const VF one = hn::Set(df, 1.0f);
    const VF c = hn::IfThenElseZero(x > hn::Zero(df), hn::IfThenElse(x < one, x, one));
    const VF f = hn::Mul(c, hn::Set(df, float(TransferTable::kEntries - 1)));
    const VI i = hn::Min(hn::ConvertTo(di, f), hn::Set(di, TransferTable::kEntries - 2));
    const VF t = hn::Sub(f, hn::ConvertTo(df, i));
    (void)mask;
    const VF u = hn::Sub(one, t);
    const auto channel = [&](int ch) {  // lerp(Color a, Color b, t) = a (1 - t) + b t
      VF a, b;
      gatherPair(tables_.straight[ch].data(), i, a, b);
      return hn::Add(hn::Mul(a, u), hn::Mul(b, t));
    };
    r = channel(0), g = channel(1), b = channel(2);
  }

  // Pre-integration (PreIntegratedTable::segment) for one half of the lanes,
  // in double: optical depth, and the mean colour when kColour.
  struct Segment {
    VD depth;
    VD r, g, b;  // straight mean colour (float values, as Color)
  };
  template <bool kColour>
  static HWY_INLINE Segment segmentHalf(const PreIntegratedTable& pre, VD xf, VD xb, VD xm, MD mask, double voxels) {
    // `mask`: the lanes asked for; the others may hold anything.
    const DD dd;
    const DL dl;
    const DIH dih;
    constexpr int kE = PreIntegratedTable::kEntries;
    const VD zero = hn::Zero(dd), one = hn::Set(dd, 1.0);
    // at(x): the prefix integrals at x, interpolated between entries.
    struct At {
      VL i;
      VD u;
    };
    const auto at = [&](VD x) {
      // x is a float value: clamp in float terms (exact in double), then scale in double.
      const VD c = hn::IfThenElseZero(x > zero, hn::IfThenElse(x < one, x, one));
      const VD f = hn::Mul(c, hn::Set(dd, double(kE - 1)));
      // In [0, kE - 2] whatever x is (NaN -> 0): every lane reads inside the table.
      const hn::Vec<DIH> i = hn::Min(hn::DemoteTo(dih, f), hn::Set(dih, kE - 2));
      At a;
      a.i = hn::PromoteTo(dl, i);
      a.u = hn::Sub(f, hn::PromoteTo(dd, i));
      return a;
    };
    // The prefix integrals at F and B: P alone for a map, (P, Kr, Kg, Kb)
    // for colour, from both entries' rows.
    const double* table = pre.prefix();
    struct Prefix {
      VD p, r, g, b;
    };
    const auto lerped = [&](const At& a) {
      Prefix q;
      const auto lerp = [&](VD t0, VD t1) { return hn::Add(t0, hn::Mul(hn::Sub(t1, t0), a.u)); };
      if constexpr (kColour) {
        VD e[8];
        entryRows(table, a.i, e);
        q.p = lerp(e[0], e[4]), q.r = lerp(e[1], e[5]), q.g = lerp(e[2], e[6]), q.b = lerp(e[3], e[7]);
      } else {
        const VL i4 = hn::ShiftLeft<2>(a.i);
        q.p = lerp(hn::GatherIndex(dd, table, i4), hn::GatherIndex(dd, table + 4, i4));
      }
      return q;
    };
    const At F = at(xf), B = at(xb);
    const Prefix front = lerped(F), back = lerped(B);
    const VD dx = hn::Sub(xb, xf);
    const VD dp = hn::Sub(back.p, front.p);
    const VD vox = hn::Set(dd, voxels);
    Segment s;
    s.depth = hn::Div(hn::Mul(vox, dp), dx);
    const MD hasDepth = hn::Abs(dp) > zero;
    s.depth = hn::IfThenElseZero(hasDepth, s.depth);
    if constexpr (kColour) {
      const VD safe = hn::IfThenElse(hasDepth, dp, one);
      const auto colour = [&](VD kb, VD kf) { return toFloatValues(hn::Div(hn::Sub(kb, kf), safe)); };
      s.r = colour(back.r, front.r), s.g = colour(back.g, front.g), s.b = colour(back.b, front.b);
    }
    // Degenerate segments (|x_b - x_f| below kDegenerate): the point limit at the float midpoint.
    const MD degenerate = hn::And(mask, hn::Abs(dx) < hn::Set(dd, PreIntegratedTable::kDegenerate));
    if (!hn::AllFalse(dd, degenerate)) {
      const MD inRange = hn::And(degenerate, hn::And(xm >= zero, xm <= one));
      // entryOf(x) = min(int(x * 4095f), 4094): the product in float.
      const VD fm = toFloatValues(hn::Mul(xm, hn::Set(dd, double(kE - 1))));
      hn::Vec<DIH> im = hn::Min(hn::DemoteTo(dih, hn::IfThenElseZero(inRange, fm)), hn::Set(dih, kE - 2));
      const VL i = hn::ShiftLeft<2>(hn::IfThenElseZero(hn::RebindMask(dl, inRange), hn::PromoteTo(dl, im)));
      const VD p0 = hn::GatherIndex(dd, table, i), p1 = hn::GatherIndex(dd, table + 4, i);
      const VD dpp = hn::Sub(p1, p0);
      const MD positive = hn::And(inRange, dpp > zero);
      const VD depth = hn::Mul(hn::Mul(vox, dpp), hn::Set(dd, double(kE - 1)));
      s.depth = hn::IfThenElse(degenerate, hn::IfThenElseZero(positive, depth), s.depth);
      if constexpr (kColour) {
        const VD safe = hn::IfThenElse(positive, dpp, one);
        const auto colour = [&](int ch) {
          const double* k = table + 1 + ch;
          return toFloatValues(hn::Div(hn::Sub(hn::GatherIndex(dd, k + 4, i), hn::GatherIndex(dd, k, i)), safe));
        };
        s.r = hn::IfThenElse(degenerate, colour(0), s.r);
        s.g = hn::IfThenElse(degenerate, colour(1), s.g);
        s.b = hn::IfThenElse(degenerate, colour(2), s.b);
      }
    }
    return s;
  }
  // Entries i and i + 1 of the pre-integrated prefix table (P, Kr, Kg, Kb
  // each) for every lane: e[0..3] of entry i, e[4..7] of entry i + 1. One
  // 64-byte row per lane, transposed, where the instruction set has it
  // (AVX-512: 8 loads and 24 shuffles for 8 gathers; AVX2 likewise), else
  // gathered.
  static HWY_INLINE void entryRows(const double* table, VL i, VD* e) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
    if constexpr (NH == 8) {
      HWY_ALIGN int64_t idx[8];
      hn::Store(i, DL(), idx);
      __m512d r[8], t[8], u[8];
      for (int j = 0; j < 8; ++j) r[j] = _mm512_loadu_pd(table + 4 * idx[j]);
      // r[j] = row of lane j; t: pairs of rows by even and odd fields.
      for (int j = 0; j < 4; ++j) {
        t[2 * j] = _mm512_unpacklo_pd(r[2 * j], r[2 * j + 1]);
        t[2 * j + 1] = _mm512_unpackhi_pd(r[2 * j], r[2 * j + 1]);
      }
      // u: fields (0, 4), (2, 6), (1, 5), (3, 7) of rows 0-3, then of rows 4-7.
      for (int h = 0; h < 2; ++h) {
        const __m512d* q = t + 4 * h;
        u[4 * h + 0] = _mm512_shuffle_f64x2(q[0], q[2], 0x88);
        u[4 * h + 1] = _mm512_shuffle_f64x2(q[0], q[2], 0xDD);
        u[4 * h + 2] = _mm512_shuffle_f64x2(q[1], q[3], 0x88);
        u[4 * h + 3] = _mm512_shuffle_f64x2(q[1], q[3], 0xDD);
      }
      const int field[4][2] = {{0, 4}, {2, 6}, {1, 5}, {3, 7}};
      for (int k = 0; k < 4; ++k) {
        e[field[k][0]] = VD{_mm512_shuffle_f64x2(u[k], u[4 + k], 0x88)};
        e[field[k][1]] = VD{_mm512_shuffle_f64x2(u[k], u[4 + k], 0xDD)};
      }
      return;
    }
#elif HWY_TARGET == HWY_AVX2
    if constexpr (NH == 4) {
      HWY_ALIGN int64_t idx[4];
      hn::Store(i, DL(), idx);
      for (int entry = 0; entry < 2; ++entry) {
        __m256d r[4];
        for (int j = 0; j < 4; ++j) r[j] = _mm256_loadu_pd(table + 4 * idx[j] + 4 * entry);
        const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]), t1 = _mm256_unpackhi_pd(r[0], r[1]);
        const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]), t3 = _mm256_unpackhi_pd(r[2], r[3]);
        e[4 * entry + 0] = VD{_mm256_permute2f128_pd(t0, t2, 0x20)};
        e[4 * entry + 1] = VD{_mm256_permute2f128_pd(t1, t3, 0x20)};
        e[4 * entry + 2] = VD{_mm256_permute2f128_pd(t0, t2, 0x31)};
        e[4 * entry + 3] = VD{_mm256_permute2f128_pd(t1, t3, 0x31)};
      }
      return;
    }
#endif
    const DD dd;
    const VL i4 = hn::ShiftLeft<2>(i);
    for (int k = 0; k < 8; ++k) e[k] = hn::GatherIndex(dd, table + k, i4);
  }
  // Rounds double lanes to float values (kept in double).
  static HWY_INLINE VD toFloatValues(VD v) { return hn::PromoteTo(DD(), hn::DemoteTo(DH(), v)); }
  // PreIntegratedClassify::at: opacity 1 - exp(-depth), 0 where depth <= 0.
  static HWY_INLINE VD opacityOf(VD depth) {
    const DD dd;
    const MD positive = depth > hn::Zero(dd);
    return hn::IfThenElseZero(positive, hn::Neg(hn::Expm1(dd, hn::Neg(hn::IfThenElseZero(positive, depth)))));
  }

  // --- shading: Blinn-Phong with the frame's light (farm/shading/), per lane ------

  // x^s for x in [0, ~1]: exact squarings for an integer exponent, else exp(s log x); in double.
  static HWY_INLINE VD powHalf(VD x, float s) {
    const DD dd;
    const MD positive = x > hn::Zero(dd);
    if (s == std::floor(s) && s >= 0 && s <= 64) {
      VD result = hn::Set(dd, 1.0), base = x;
      for (unsigned e = unsigned(s); e; e >>= 1) {
        if (e & 1) result = hn::Mul(result, base);
        base = hn::Mul(base, base);
      }
      return s == 0 ? result : hn::IfThenElseZero(positive, result);
    }
    const VD safe = hn::IfThenElse(positive, x, hn::Set(dd, 1.0));
    return hn::IfThenElseZero(positive, hn::Exp(dd, hn::Mul(hn::Set(dd, double(s)), hn::Log(dd, safe))));
  }
  static HWY_INLINE VF clamp01(VF v) {
    const DF df;
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    return hn::IfThenElse(v < zero, zero, hn::IfThenElse(v > one, one, v));
  }
  static HWY_INLINE VF dot3(VF ax, VF ay, VF az, VF bx, VF by, VF bz) {
    return hn::Add(hn::Add(hn::Mul(ax, bx), hn::Mul(ay, by)), hn::Mul(az, bz));
  }
  // BlinnPhong::shade of straight colour c with the gradient g and the ray
  // direction w, for the frame's light (march::Lighting), without shadows.
  HWY_INLINE void shade(VF& r, VF& g, VF& b, VF gx, VF gy, VF gz, VF wx, VF wy, VF wz) const {
    const DF df;
    const march::Lighting& light = m_.model.light;
    const BlinnPhong& P = light.model;
    const VF zero = hn::Zero(df);
    const VF len = hn::Sqrt(dot3(gx, gy, gz, gx, gy, gz));
    const MF lit = len > hn::Set(df, 1e-12f);
    const VF safe = hn::IfThenElse(lit, len, hn::Set(df, 1.0f));
    VF ndl, ndh;
    Color L;
    if (!light.sceneLight) {
      L = light.head.radiance;
      ndl = hn::Div(hn::Abs(dot3(gx, gy, gz, wx, wy, wz)), safe);  // l = v = h = -w, two-sided
      ndh = ndl;
    } else {
      const DirectionalLight& dl = light.scene;
      L = dl.radiance;
      const VF vx = hn::Neg(wx), vy = hn::Neg(wy), vz = hn::Neg(wz);
      // The normal turned towards the viewer, normalised.
      const MF flip = dot3(gx, gy, gz, vx, vy, vz) < zero;
      const VF nx = hn::Div(hn::IfThenElse(flip, hn::Neg(gx), gx), safe);
      const VF ny = hn::Div(hn::IfThenElse(flip, hn::Neg(gy), gy), safe);
      const VF nz = hn::Div(hn::IfThenElse(flip, hn::Neg(gz), gz), safe);
      const VF lx = hn::Set(df, dl.towards.x), ly = hn::Set(df, dl.towards.y), lz = hn::Set(df, dl.towards.z);
      ndl = hn::Max(zero, dot3(nx, ny, nz, lx, ly, lz));
      // normalize(l + v): zero where l + v is.
      const VF hx = hn::Add(lx, vx), hy = hn::Add(ly, vy), hz = hn::Add(lz, vz);
      const VF hl = hn::Sqrt(dot3(hx, hy, hz, hx, hy, hz));
      const MF hok = hl > zero;
      const VF hs = hn::IfThenElse(hok, hl, hn::Set(df, 1.0f));
      const VF nh = hn::IfThenElseZero(
          hok, dot3(nx, ny, nz, hn::Div(hx, hs), hn::Div(hy, hs), hn::Div(hz, hs)));
      ndh = hn::IfThenElseZero(ndl > zero, hn::Max(zero, nh));
    }
    const VF pw = join(powHalf(low(ndh), P.shininess), powHalf(high(ndh), P.shininess));
    const VF spec = hn::Mul(hn::Set(df, P.ks), pw);
    const VF kdl = hn::Mul(hn::Set(df, P.kd), ndl);
    const VF ka = hn::Set(df, P.ka);
    const auto channel = [&](VF c, float radiance) {
      const VF Lc = hn::Set(df, radiance);
      return hn::IfThenElse(lit, clamp01(hn::Add(hn::Mul(c, hn::Add(ka, hn::Mul(kdl, Lc))), hn::Mul(spec, Lc))), c);
    };
    r = channel(r, L.r), g = channel(g, L.g), b = channel(b, L.b);
  }

  // --- per-lane state -------------------------------------------------------------

  struct Lanes {
    HWY_ALIGN float ox[N], oy[N], oz[N], dx[N], dy[N], dz[N];
    HWY_ALIGN float ix[N], iy[N], iz[N];  // 1 / d
    HWY_ALIGN float wx[N], wy[N], wz[N];  // world direction (shading)
    HWY_ALIGN float t0[N], a[N], b[N];    // grid origin, interval
    HWY_ALIGN int32_t k[N], kEnd[N], ka[N], kb[N];
    HWY_ALIGN int32_t bx[N], by[N], bz[N];   // the cursor's brick
    HWY_ALIGN int32_t base[kSteps][N];       // its pool offsets (-1: background)
    HWY_ALIGN float lastEnd[N], lastValue[N];  // pre-integration: the last piece's back end
  };
  // The pieces sampled by one step and classified by the next (step()).
  struct Pending {
    HWY_ALIGN float x[N], xf[N], xb[N];         // normalised values: midpoint, front, back
    HWY_ALIGN float px[N], py[N], pz[N];        // the midpoint (shading's gradient)
    HWY_ALIGN float start[N], length[N];        // the piece (maps' layers)
    double fraction[N];                         // of a whole segment, for pieces cut by an interval's end
  };
  struct ColorAcc {
    HWY_ALIGN float r[N], g[N], b[N];  // as ColorModel::Ray: colour in float, transmittance in double
    HWY_ALIGN double T[N];
  };
  struct MapsAcc {
    HWY_ALIGN double T[kMaps][N];
    HWY_ALIGN int32_t live[N];
  };
  // MapsModel::Layers, a lane per ray.
  struct LayersAcc {
    HWY_ALIGN double runT[kMaps][N], runW[kMaps][N], runS[kMaps][N], restW[kMaps][N], restS[kMaps][N];
    HWY_ALIGN double up[kMaps][N], down[kMaps][N];
    HWY_ALIGN int32_t state[kMaps][N];
  };
  struct NoLayersAcc {};
  using Acc = std::conditional_t<MT::kMaps, MapsAcc, ColorAcc>;
  // The colour accumulators in registers while march() steps (T in two
  // halves of double lanes), in acc_ between calls: there they were loaded and stored every step.
  struct ColorRegs {
    VF r, g, b;
    VD T[2];
  };
  struct NoRegs {};
  using Regs = std::conditional_t<MT::kMaps, NoRegs, ColorRegs>;
  Regs loadRegs() const {
    Regs R{};
    if constexpr (!MT::kMaps) {
      const DF df;
      const DD dd;
      R.r = hn::Load(df, acc_.r), R.g = hn::Load(df, acc_.g), R.b = hn::Load(df, acc_.b);
      for (size_t h = 0; h < 2; ++h) R.T[h] = hn::Load(dd, acc_.T + h * NH);
    }
    return R;
  }
  void storeRegs(const Regs& R) {
    if constexpr (!MT::kMaps) {
      const DF df;
      const DD dd;
      hn::Store(R.r, df, acc_.r), hn::Store(R.g, df, acc_.g), hn::Store(R.b, df, acc_.b);
      for (size_t h = 0; h < 2; ++h) hn::Store(R.T[h], dd, acc_.T + h * NH);
    }
    (void)R;
  }

  // Per-iteration scratch: the pieces cut by an interval's end.
  struct Ends {
    HWY_ALIGN float start[N], length[N];
  };

  template <class C>
  static HWY_INLINE StepSample scalarAt(const C& cls, float x, float xf, float xb, double fraction) {
    march::PieceValues v;
    v.x = x, v.xf = xf, v.xb = xb;
    return cls.at(v, fraction);
  }

  struct Counters {
    uint64_t samples = 0, skipped = 0, visited = 0, gradients = 0, early = 0;
  };
  // One piece for every active lane (kFull: every lane is and none is
  // draining): samples it, then classifies and composites the pieces the
  // last step sampled (the pipeline of the file's comment; measured in
  // bench_renderer). False when a lane is done or draining.
  template <bool kFull>
  bool step(Counters& n, Regs& R);
  // The classification half of step(), of the pieces in P: returns the lanes that terminated.
  uint32_t classifyPending(const Pending& P, Counters& n, Regs& R);

  // Marcher::marchRange's brick entry for the `changed` lanes, whose piece
  // lies in brick (bx, by, bz), not the cursor's: another renderer's brick
  // passes the piece over (the cursor stays); a transparent one passes it
  // and jumps k to the last piece before the brick's exit (re-examined).
  // Returns the lanes whose piece is passed over; `entered` says which
  // lanes entered a brick to march (visited) or to skip.
  struct Entered {
    uint32_t visited, skipped;
  };
  uint32_t enterBricks(uint32_t changed, VI bx, VI by, VI bz, Entered& entered);

  // The model's part of one iteration: adds the pieces of `sample` lanes;
  // returns the lanes whose ray has terminated.
  // `fraction`: of the pieces cut by an interval's end (lanes of `ends`).
  uint32_t addColor(uint32_t sample, uint32_t ends, VF x, VF xf, VF xb, VF px, VF py, VF pz, const double* fraction,
                    uint64_t& gradients, Regs& R);
  uint32_t addMaps(uint32_t sample, uint32_t ends, VF x, VF xf, VF xb, VF start, VF length, const double* fraction);
  // MapsModel::add's layers of map i for the lanes of addLo/addHi (opacity
  // a, what it adds to the opacity `seen`, transmittance after the piece n),
  // in the same operations.
  void addLayers(int i, MD addLo, MD addHi, VD aLo, VD aHi, VD seenLo, VD seenHi, VD nLo, VD nHi, VF x, VF start,
                 VF length, uint32_t ends, const double* fraction);

  const Scalar& m_;
  const simd::PacketTables& tables_;
  Vec3i dims_;
  StepVoxels steps_[kSteps];
  float w_ = 0;
  int32_t gx_ = 1, gy_ = 1;
  int maps_ = 1;
  Lanes L_{};
  Ends E_{};
  Pending P_[2]{};  // this step's pieces and the last step's, by turns
  int pp_ = 0;
  Acc acc_{};
  std::conditional_t<MT::kLayers, LayersAcc, NoLayersAcc> layers_{};
  uint32_t active_ = 0, transparent_ = 0, terminated_ = 0;
  // Lanes whose last step sampled a piece still to classify (those cut
  // short by an interval's end: pendingEnds_), and lanes past their interval's last
  // piece that stay active until it is.
  uint32_t pending_ = 0, pendingEnds_ = 0, draining_ = 0;
};

template <class DF, class Access, class Model>
void PacketMarcher<DF, Access, Model>::resetAccumulators(size_t l) {
  if constexpr (MT::kMaps) {
    for (int i = 0; i < maps_; ++i) acc_.T[i][l] = 1;
    if constexpr (MT::kLayers)
      for (int i = 0; i < maps_; ++i) {
        LayersAcc& a = layers_;
        a.runT[i][l] = 1, a.runW[i][l] = a.runS[i][l] = a.restW[i][l] = a.restS[i][l] = a.up[i][l] = a.down[i][l] = 0;
        a.state[i][l] = 0;
      }
    acc_.live[l] = maps_;
  } else {
    acc_.r[l] = acc_.g[l] = acc_.b[l] = 0;
    acc_.T[l] = 1;
  }
}

template <class DF, class Access, class Model>
void PacketMarcher<DF, Access, Model>::storeRay(size_t l, typename Model::Ray& r) const {
  if constexpr (MT::kMaps) {
    for (int i = 0; i < maps_; ++i) r.T[i] = acc_.T[i][l];
    if constexpr (MT::kLayers)
      for (int i = 0; i < maps_; ++i) {
        const LayersAcc& a = layers_;
        auto& o = r.layers;
        o.runT[i] = a.runT[i][l], o.runW[i] = a.runW[i][l], o.runS[i] = a.runS[i][l];
        o.restW[i] = a.restW[i][l], o.restS[i] = a.restS[i][l], o.up[i] = a.up[i][l], o.down[i] = a.down[i][l];
        o.state[i] = a.state[i][l];
      }
    r.live = acc_.live[l];
  } else {
    r.r = acc_.r[l], r.g = acc_.g[l], r.b = acc_.b[l], r.T = acc_.T[l];
  }
}

template <class DF, class Access, class Model>
void PacketMarcher<DF, Access, Model>::setRay(size_t l, const typename Model::Ray& r) {
  if constexpr (MT::kMaps) {
    for (int i = 0; i < maps_; ++i) acc_.T[i][l] = r.T[i];
    if constexpr (MT::kLayers)
      for (int i = 0; i < maps_; ++i) {
        LayersAcc& a = layers_;
        const auto& o = r.layers;
        a.runT[i][l] = o.runT[i], a.runW[i][l] = o.runW[i], a.runS[i][l] = o.runS[i];
        a.restW[i][l] = o.restW[i], a.restS[i][l] = o.restS[i], a.up[i][l] = o.up[i], a.down[i][l] = o.down[i];
        a.state[i][l] = o.state[i];
      }
    acc_.live[l] = r.live;
  } else {
    acc_.r[l] = r.r, acc_.g[l] = r.g, acc_.b[l] = r.b, acc_.T[l] = r.T;
  }
}

template <class DF, class Access, class Model>
void PacketMarcher<DF, Access, Model>::march(size_t minActive, RenderStats& st) {
  Counters n;
  minActive = std::max<size_t>(minActive, 1);
  Regs R = loadRegs();  // lanes change rays only between calls
  while (size_t(hwy::PopCount(active_)) >= minActive) {
    if (active_ == kAll && !draining_) {
      // Every lane busy: the data path does not depend on which lanes are.
      // Stops when a lane is done or draining.
      while (step<true>(n, R)) {
      }
    } else {
      step<false>(n, R);
    }
  }
  storeRegs(R);
  st.samples += n.samples;
  st.bricksSkipped += n.skipped;
  st.bricksVisited += n.visited;
  st.gradients += n.gradients;
  st.raysTerminatedEarly += n.early;
  if constexpr (Access::kBlend) st.blendedSamples += n.samples;
}

template <class DF, class Access, class Model>
template <bool kFull>
HWY_INLINE bool PacketMarcher<DF, Access, Model>::step(Counters& n, Regs& R) {
  const DF df;
  const DI di;
  const float dt = m_.s.dt;
  const VF dtV = hn::Set(df, dt), halfV = hn::Set(df, 0.5f);
  // Sampling does not wait for the last pieces' compositing: a lane that
  // terminates there has its piece of this step dropped below (and the
  // brick it entered uncounted), as if it had never been sampled.
  const uint32_t active = kFull ? kAll : active_ & ~draining_;
  Pending& P = P_[pp_];
  const VI k = hn::Load(di, L_.k);
  const VF t0 = hn::Load(df, L_.t0);
  // The piece: a whole segment, or (at the interval's ends) cut by a or b.
  VF start = hn::Add(t0, hn::Mul(hn::ConvertTo(df, k), dtV));
  VF length = dtV;
  const uint32_t ends = active & bitsOf(di, hn::Or(k == hn::Load(di, L_.ka), k == hn::Load(di, L_.kb)));
  // Of those, the pieces shorter than a segment: a whole one classifies in
  // the vectors (point classification: exactly as the scalar code, which
  // leaves a fraction of 1 alone; pre-integration keeps the scalar segment).
  uint32_t cut = MT::kPre ? ends : 0;
  if (ends) {
    for (uint32_t e = ends; e; e &= e - 1) {
      const size_t l = size_t(hwy::Num0BitsBelowLS1Bit_Nonzero32(e));
      const RayPiece pc = RayGrid(L_.t0[l], dt).piece(L_.k[l], L_.a[l], L_.b[l]);
      E_.start[l] = pc.start, E_.length[l] = pc.length, P.fraction[l] = pc.fraction;
      if (pc.fraction != 1.0) cut |= 1u << l;
    }
    const MF em = maskOf(df, ends);
    start = hn::IfThenElse(em, hn::Load(df, E_.start), start);
    length = hn::IfThenElse(em, hn::Load(df, E_.length), length);
  }
  const uint32_t pieces = active & bitsOf(df, length > hn::Zero(df));

  // The midpoint's cell and brick.
  const VF ox = hn::Load(df, L_.ox), oy = hn::Load(df, L_.oy), oz = hn::Load(df, L_.oz);
  const VF dx = hn::Load(df, L_.dx), dy = hn::Load(df, L_.dy), dz = hn::Load(df, L_.dz);
  const VF mid = hn::Add(start, hn::Mul(halfV, length));
  VF px, py, pz;
  clampedAt(ox, oy, oz, dx, dy, dz, mid, px, py, pz);
  const Cells c = cellsOf(px, py, pz);
  const VI bx = hn::ShiftRight<3>(c.cx), by = hn::ShiftRight<3>(c.cy), bz = hn::ShiftRight<3>(c.cz);
  const auto same = hn::And(hn::And(bx == hn::Load(di, L_.bx), by == hn::Load(di, L_.by)), bz == hn::Load(di, L_.bz));
  const uint32_t changed = pieces & ~bitsOf(di, same);
  Entered entered{};
  const uint32_t passed = changed ? enterBricks(changed, bx, by, bz, entered) : 0;
  const uint32_t sample = pieces & ~passed & ~transparent_;

  if (sample) {
    VF x = hn::Zero(df);
    if constexpr (MT::kPre) {
      const MF sm = maskOf(df, sample);
      const VF end = hn::Add(start, length);
      const VF xb = valueAt(ox, oy, oz, dx, dy, dz, end);
      const VF lastEnd = hn::Load(df, L_.lastEnd), lastValue = hn::Load(df, L_.lastValue);
      const MF reuse = start == lastEnd;
      VF xf = lastValue;
      if (sample & ~bitsOf(df, reuse)) xf = hn::IfThenElse(reuse, lastValue, valueAt(ox, oy, oz, dx, dy, dz, start));
      x = hn::Mul(halfV, hn::Add(xf, xb));
      hn::Store(hn::IfThenElse(sm, end, lastEnd), df, L_.lastEnd);
      hn::Store(hn::IfThenElse(sm, xb, lastValue), df, L_.lastValue);
      hn::Store(xf, df, P.xf), hn::Store(xb, df, P.xb);
    } else {
      VF v[kSteps];
      for (int s = 0; s < kSteps; ++s) v[s] = cellValue(s, hn::Load(di, L_.base[s]), c);
      x = normalise(blend(v));
    }
    hn::Store(x, df, P.x);
    if constexpr (MT::kShade) hn::Store(px, df, P.px), hn::Store(py, df, P.py), hn::Store(pz, df, P.pz);
    if constexpr (MT::kLayers) hn::Store(start, df, P.start), hn::Store(length, df, P.length);
  }

  // The last step's pieces, classified and composited while this step's gathers are on their way.
  const uint32_t done = pending_ ? classifyPending(P_[pp_ ^ 1], n, R) : 0;
  const uint32_t kept = sample & ~done;
  n.visited += uint64_t(hwy::PopCount(entered.visited & ~done));
  n.skipped += uint64_t(hwy::PopCount(entered.skipped & ~done));
  pending_ = kept;
  pendingEnds_ = cut & kept;
  pp_ ^= 1;

  // Next piece; a lane past its last one leaves once that piece is classified.
  const VI next = hn::Add(hn::Load(di, L_.k), hn::Set(di, 1));
  hn::Store(next, di, L_.k);
  const uint32_t past = active & ~done & ~bitsOf(di, hn::Add(hn::Load(di, L_.kEnd), hn::Set(di, 1)) > next);  // next > kEnd
  const uint32_t left = done | draining_ | (past & ~kept);
  active_ &= ~left;
  draining_ = past & kept;
  return (left | draining_) == 0;
}

template <class DF, class Access, class Model>
HWY_INLINE uint32_t PacketMarcher<DF, Access, Model>::classifyPending(const Pending& P, Counters& n, Regs& R) {
  const DF df;
  const uint32_t sample = pending_, ends = pendingEnds_;
  n.samples += uint64_t(hwy::PopCount(sample));
  const VF x = hn::Load(df, P.x);
  const VF xf = MT::kPre ? hn::Load(df, P.xf) : hn::Zero(df), xb = MT::kPre ? hn::Load(df, P.xb) : hn::Zero(df);
  uint32_t done;
  if constexpr (MT::kMaps) {
    const VF start = MT::kLayers ? hn::Load(df, P.start) : hn::Zero(df);
    const VF length = MT::kLayers ? hn::Load(df, P.length) : hn::Zero(df);
    done = addMaps(sample, ends, x, xf, xb, start, length, P.fraction);
    (void)R;
  } else {
    const VF px = MT::kShade ? hn::Load(df, P.px) : hn::Zero(df), py = MT::kShade ? hn::Load(df, P.py) : hn::Zero(df);
    const VF pz = MT::kShade ? hn::Load(df, P.pz) : hn::Zero(df);
    done = addColor(sample, ends, x, xf, xb, px, py, pz, P.fraction, n.gradients, R);
  }
  if (done) {
    terminated_ |= done;
    n.early += uint64_t(hwy::PopCount(done));
  }
  return done;
}

template <class DF, class Access, class Model>
uint32_t PacketMarcher<DF, Access, Model>::enterBricks(uint32_t changed, VI bx, VI by, VI bz, Entered& out) {
  const DF df;
  const DI di;
  const Bounds3i& own = m_.s.owned;
  const auto inside = [&](VI b, int lo, int hi) {
    return hn::And(b > hn::Set(di, lo - 1), hn::Set(di, hi) > b);
  };
  const uint32_t entered =
      changed & bitsOf(di, hn::And(hn::And(inside(bx, own.lo.x, own.hi.x), inside(by, own.lo.y, own.hi.y)),
                                   inside(bz, own.lo.z, own.hi.z)));
  uint32_t passed = changed & ~entered;  // another renderer's bricks
  if (!entered) return passed;
  const hn::Mask<DI> em = maskOf(di, entered);
  const Vec3i n = own.hi - own.lo;
  VI cell = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::Sub(bz, hn::Set(di, own.lo.z)), hn::Set(di, n.y)),
                                    hn::Sub(by, hn::Set(di, own.lo.y))),
                            hn::Set(di, n.x)),
                    hn::Sub(bx, hn::Set(di, own.lo.x)));
  const VI state = hn::GatherIndex(di, tables_.bricks.data(), hn::IfThenElseZero(em, cell));
  hn::Store(hn::IfThenElse(em, bx, hn::Load(di, L_.bx)), di, L_.bx);
  hn::Store(hn::IfThenElse(em, by, hn::Load(di, L_.by)), di, L_.by);
  hn::Store(hn::IfThenElse(em, bz, hn::Load(di, L_.bz)), di, L_.bz);
  const uint32_t clear = entered & bitsOf(di, state > hn::Set(di, simd::PacketTables::kTransparent));
  const uint32_t opaque = entered & ~clear;
  transparent_ = (transparent_ & ~entered) | opaque;
  out.visited = clear, out.skipped = opaque;
  passed |= opaque;
  if (clear) {
    const hn::Mask<DI> cm = maskOf(di, clear);
    hn::Store(hn::IfThenElse(cm, state, hn::Load(di, L_.base[0])), di, L_.base[0]);
    if constexpr (kSteps == 2) {
      // The second step's brick: its own id at the same place.
      const VI global = hn::Add(hn::Mul(hn::Add(hn::Mul(bz, hn::Set(di, gy_)), by), hn::Set(di, gx_)), bx);
      const VI id = hn::GatherIndex(di, steps_[1].ids, hn::IfThenElseZero(cm, global));
      const VI base = hn::IfThenElse(id < hn::Zero(di), hn::Set(di, -1), hn::Mul(id, hn::Set(di, kPaddedVoxels)));
      hn::Store(hn::IfThenElse(cm, base, hn::Load(di, L_.base[1])), di, L_.base[1]);
    }
  }
  if (opaque) {
    // The rays from the lanes' state (passing them as arguments costs the
    // caller spills of its registers on every brick entry).
    const VF ox = hn::Load(df, L_.ox), oy = hn::Load(df, L_.oy), oz = hn::Load(df, L_.oz);
    const VF dx = hn::Load(df, L_.dx), dy = hn::Load(df, L_.dy), dz = hn::Load(df, L_.dz);
    const VF t0 = hn::Load(df, L_.t0);
    // Transparent: clipRay against the brick's sample region (VolumeInfo::sampleRegion), then the jump.
    const auto axis = [&](VI b, int dim, VF o, VF d, VF inv, VF& tin, VF& tout, hn::Mask<DF>& miss) {
      const VI lo8 = hn::ShiftLeft<3>(b), hi8 = hn::ShiftLeft<3>(hn::Add(b, hn::Set(di, 1)));
      const VF lo = hn::IfThenElse(hn::RebindMask(df, b > hn::Zero(di)), hn::ConvertTo(df, lo8), hn::Set(df, -0.5f));
      const VF hi = hn::IfThenElse(hn::RebindMask(df, hi8 > hn::Set(di, dim - 1)), hn::Set(df, float(dim) - 0.5f),
                                   hn::ConvertTo(df, hi8));
      clipAxis<DF>(o, d, inv, lo, hi, tin, tout, miss);
    };
    VF tin = hn::Zero(df), tout = hn::Set(df, std::numeric_limits<float>::max());
    hn::Mask<DF> miss = hn::Lt(tin, tin);  // none
    axis(bx, dims_.x, ox, dx, hn::Load(df, L_.ix), tin, tout, miss);
    axis(by, dims_.y, oy, dy, hn::Load(df, L_.iy), tin, tout, miss);
    axis(bz, dims_.z, oz, dz, hn::Load(df, L_.iz), tin, tout, miss);
    const uint32_t jump = opaque & ~bitsOf(df, miss) & bitsOf(df, tin <= tout);
    if (jump) {
      const VF f = hn::Floor(hn::Sub(hn::Div(hn::Sub(tout, t0), hn::Set(df, m_.s.dt)), hn::Set(df, 0.5f)));
      const VI target = hn::Sub(hn::ConvertTo(di, f), hn::Set(di, 1));
      const VI k = hn::Load(di, L_.k);
      const VI to = hn::Max(k, target);
      // Marcher::marchRange's check of the piece after the jump, computed as
      // step() computes a midpoint: it passes the piece when it is a whole one
      // still in this brick, so that no step is spent on it (8 % of a frame's
      // lane steps in bench_renderer).
      const VI n = hn::Add(to, hn::Set(di, 1));
      const VF dtV = hn::Set(df, m_.s.dt);
      const VF mid = hn::Add(hn::Add(t0, hn::Mul(hn::ConvertTo(df, n), dtV)), hn::Mul(hn::Set(df, 0.5f), dtV));
      VF px, py, pz;
      clampedAt(ox, oy, oz, dx, dy, dz, mid, px, py, pz);
      const Cells c = cellsOf(px, py, pz);
      const auto here =
          hn::And(hn::And(hn::ShiftRight<3>(c.cx) == bx, hn::ShiftRight<3>(c.cy) == by), hn::ShiftRight<3>(c.cz) == bz);
      const auto whole = hn::And(hn::And(n != hn::Load(di, L_.ka), n != hn::Load(di, L_.kb)), hn::Load(di, L_.kEnd) > to);
      hn::Store(hn::IfThenElse(maskOf(di, jump), hn::IfThenElse(hn::And(here, whole), n, to), k), di, L_.k);
    }
  }
  return passed;
}

template <class DF, class Access, class Model>
HWY_INLINE uint32_t PacketMarcher<DF, Access, Model>::addColor(uint32_t sample, uint32_t ends, VF x, VF xf, VF xb,
                                                               VF px, VF py, VF pz, const double* fraction,
                                                               uint64_t& gradients, Regs& R) {
  const DF df;
  const DD dd;
  const auto& cls = m_.model.cls;
  const MF sm = maskOf(df, sample);
  Sample s;
  VF cr = hn::Zero(df), cg = cr, cb = cr;  // straight colour (shading)
  if constexpr (MT::kPre) {
    const double voxels = cls.pre->step();
    const VF mid = x;  // 0.5f * (xf + xb), as segment() takes it
    const Segment lo = segmentHalf<true>(*cls.pre, low(xf), low(xb), low(mid), lowMask(sample), voxels);
    const Segment hi = segmentHalf<true>(*cls.pre, high(xf), high(xb), high(mid), highMask(sample), voxels);
    s.alphaLo = hn::IfThenElseZero(lowMask(sample), opacityOf(lo.depth));
    s.alphaHi = hn::IfThenElseZero(highMask(sample), opacityOf(hi.depth));
    cr = join(lo.r, hi.r), cg = join(lo.g, hi.g), cb = join(lo.b, hi.b);
    // StepSample{float(colour * a)}
    s.r = join(hn::Mul(low(cr), s.alphaLo), hn::Mul(high(cr), s.alphaHi));
    s.g = join(hn::Mul(low(cg), s.alphaLo), hn::Mul(high(cg), s.alphaHi));
    s.b = join(hn::Mul(low(cb), s.alphaLo), hn::Mul(high(cb), s.alphaHi));
  } else {
    s = lookup(entryOf(x, sm));
    if constexpr (MT::kShade) straightColor(x, sm, cr, cg, cb);
  }
  if (ends) {
    // Pieces cut short by the interval's ends: the scalar classification,
    // exactly. Point lookups are the vectors' already (bit for bit): only
    // their shortening (libm) is left to do per lane.
    HWY_ALIGN float xs[N], xfs[N], xbs[N], r[N], g[N], b[N];
    HWY_ALIGN double a[N];
    if constexpr (MT::kPre) hn::Store(x, df, xs), hn::Store(xf, df, xfs), hn::Store(xb, df, xbs);
    hn::Store(s.r, df, r), hn::Store(s.g, df, g), hn::Store(s.b, df, b);
    hn::Store(s.alphaLo, dd, a), hn::Store(s.alphaHi, dd, a + NH);
    for (uint32_t e = ends; e; e &= e - 1) {
      const size_t l = size_t(hwy::Num0BitsBelowLS1Bit_Nonzero32(e));
      StepSample q;
      if constexpr (MT::kPre) q = scalarAt(cls, xs[l], xfs[l], xbs[l], fraction[l]);
      else q = march::shortened({r[l], g[l], b[l], a[l]}, fraction[l]);
      r[l] = q.r, g[l] = q.g, b[l] = q.b, a[l] = q.alpha;
    }
    s.r = hn::Load(df, r), s.g = hn::Load(df, g), s.b = hn::Load(df, b);
    s.alphaLo = hn::Load(dd, a), s.alphaHi = hn::Load(dd, a + NH);
  }
  const VD zero = hn::Zero(dd);
  const MD addLo = hn::And(lowMask(sample), s.alphaLo > zero), addHi = hn::And(highMask(sample), s.alphaHi > zero);
  VF r = s.r, g = s.g, b = s.b;  // premultiplied colour of the step
  if constexpr (MT::kShade) {
    const uint32_t lit = bitsOf(dd, addLo) | (bitsOf(dd, addHi) << NH);
    if (lit) {
      gradients += uint64_t(hwy::PopCount(lit));
      const Vec3f sp = m_.s.spacing;
      const VF one = hn::Set(df, 1.0f);
      const auto diff = [&](VF ax, VF ay, VF az, VF bx, VF by, VF bz, float h) {
        return hn::Div(hn::Sub(anywhere(ax, ay, az), anywhere(bx, by, bz)), hn::Set(df, h));
      };
      const VF gx = diff(hn::Add(px, one), py, pz, hn::Sub(px, one), py, pz, sp.x);
      const VF gy = diff(px, hn::Add(py, one), pz, px, hn::Sub(py, one), pz, sp.y);
      const VF gz = diff(px, py, hn::Add(pz, one), px, py, hn::Sub(pz, one), sp.z);
      shade(cr, cg, cb, gx, gy, gz, hn::Load(df, L_.wx), hn::Load(df, L_.wy), hn::Load(df, L_.wz));
      // float(shaded * alpha), the product in double.
      r = join(hn::Mul(low(cr), s.alphaLo), hn::Mul(high(cr), s.alphaHi));
      g = join(hn::Mul(low(cg), s.alphaLo), hn::Mul(high(cg), s.alphaHi));
      b = join(hn::Mul(low(cb), s.alphaLo), hn::Mul(high(cb), s.alphaHi));
    }
  }
  (void)px, (void)py, (void)pz, (void)gradients;
  // ColorModel::add: colour += float(T) * colour of the step (T is 0 in the
  // lanes that add nothing, which adds +0), then T -= T * alpha in double.
  const VF Tf = join(hn::IfThenElseZero(addLo, R.T[0]), hn::IfThenElseZero(addHi, R.T[1]));
  R.r = hn::Add(R.r, hn::Mul(Tf, r));
  R.g = hn::Add(R.g, hn::Mul(Tf, g));
  R.b = hn::Add(R.b, hn::Mul(Tf, b));
  const VD stop = hn::Set(dd, m_.model.stopT);
  const auto transmit = [&](VD& T, MD add, VD alpha) {
    T = hn::IfThenElse(add, hn::Sub(T, hn::Mul(T, alpha)), T);
    return bitsOf(dd, hn::And(add, T <= stop));
  };
  return transmit(R.T[0], addLo, s.alphaLo) | (transmit(R.T[1], addHi, s.alphaHi) << NH);
}

template <class DF, class Access, class Model>
uint32_t PacketMarcher<DF, Access, Model>::addMaps(uint32_t sample, uint32_t ends, VF x, VF xf, VF xb, VF start,
                                                   VF length, const double* fraction) {
  const DF df;
  const DD dd;
  const DI di;
  const auto* maps = m_.model.maps;
  const MF sm = maskOf(df, sample);
  const VD stop = hn::Set(dd, m_.model.stopT), zero = hn::Zero(dd), halfD = hn::Set(dd, 0.5);
  const MD inLo = lowMask(sample), inHi = highMask(sample);
  Entry e;
  VD xfLo, xfHi, xbLo, xbHi, xmLo, xmHi;
  if constexpr (MT::kPre) {
    xfLo = low(xf), xfHi = high(xf), xbLo = low(xb), xbHi = high(xb), xmLo = low(x), xmHi = high(x);
  } else {
    e = entryOf(x, sm);
  }
  HWY_ALIGN float xs[N], xfs[N], xbs[N];
  if (MT::kPre && ends) hn::Store(x, df, xs), hn::Store(xf, df, xfs), hn::Store(xb, df, xbs);  // for scalarAt
  VI live = hn::Load(di, acc_.live);
  for (int i = 0; i < maps_; ++i) {
    double* T = acc_.T[i];
    const VD TLo = hn::Load(dd, T), THi = hn::Load(dd, T + NH);
    const MD openLo = hn::And(inLo, TLo > stop), openHi = hn::And(inHi, THi > stop);  // this map goes on
    if (hn::AllFalse(dd, openLo) && hn::AllFalse(dd, openHi)) continue;
    if constexpr (!MT::kPre) {
      // No open lane's entries reach this map's non-zero opacities: every
      // alpha would be 0 (the scalar classification of cut pieces too), T stays.
      const simd::PacketTables::Support& sup = tables_.support[size_t(i)];
      const uint32_t open = bitsOf(dd, openLo) | (bitsOf(dd, openHi) << NH);
      const uint32_t reach = bitsOf(df, e.ok) & bitsOf(di, hn::And(e.i > hn::Set(di, sup.first - 1),
                                                                    hn::Set(di, sup.last + 1) > e.i));
      if (!(open & reach)) continue;
    }
    VD aLo, aHi;
    if constexpr (MT::kPre) {
      const double voxels = maps[i].pre->step();
      aLo = opacityOf(segmentHalf<false>(*maps[i].pre, xfLo, xbLo, xmLo, openLo, voxels).depth);
      aHi = opacityOf(segmentHalf<false>(*maps[i].pre, xfHi, xbHi, xmHi, openHi, voxels).depth);
    } else {
      lookupAlpha(tables_.alpha[size_t(i)].data(), e, aLo, aHi);
    }
    if (ends) {
      HWY_ALIGN double a[N];
      hn::Store(aLo, dd, a), hn::Store(aHi, dd, a + NH);
      for (uint32_t b = ends; b; b &= b - 1) {
        const size_t l = size_t(hwy::Num0BitsBelowLS1Bit_Nonzero32(b));
        if constexpr (MT::kPre) a[l] = scalarAt(maps[i], xs[l], xfs[l], xbs[l], fraction[l]).alpha;
        else a[l] = march::shortened({0, 0, 0, a[l]}, fraction[l]).alpha;  // the lookup is the vectors'
      }
      aLo = hn::Load(dd, a), aHi = hn::Load(dd, a + NH);
    }
    const MD addLo = hn::And(openLo, aLo > zero), addHi = hn::And(openHi, aHi > zero);
    const VD seenLo = hn::Mul(TLo, aLo), seenHi = hn::Mul(THi, aHi);  // what the piece adds to the opacity
    const VD nLo = hn::IfThenElse(addLo, hn::Sub(TLo, seenLo), TLo);
    const VD nHi = hn::IfThenElse(addHi, hn::Sub(THi, seenHi), THi);
    hn::Store(nLo, dd, T), hn::Store(nHi, dd, T + NH);
    if constexpr (MT::kLayers)
      addLayers(i, addLo, addHi, aLo, aHi, seenLo, seenHi, nLo, nHi, x, start, length, ends, fraction);
    const uint32_t closed = bitsOf(dd, hn::And(addLo, nLo <= stop)) | (bitsOf(dd, hn::And(addHi, nHi <= stop)) << NH);
    if (closed) live = hn::Sub(live, hn::IfThenElseZero(hn::RebindMask(di, maskOf(df, closed)), hn::Set(di, 1)));
  }
  hn::Store(live, di, acc_.live);
  return sample & bitsOf(di, live == hn::Zero(di));
}

template <class DF, class Access, class Model>
void PacketMarcher<DF, Access, Model>::addLayers(int i, MD addLo, MD addHi, VD aLo, VD aHi, VD seenLo, VD seenHi,
                                                 VD nLo, VD nHi, VF x, VF start, VF length, uint32_t ends,
                                                 const double* fraction) {
  if constexpr (MT::kLayers) {
    const DF df;
    const DD dd;
    const DI di;
    LayersAcc& a = layers_;
    // The run's state, as int lanes: 0 before, 1 in, 2 after.
    const uint32_t add = bitsOf(dd, addLo) | (bitsOf(dd, addHi) << NH);
    const VD run = hn::Set(dd, m_.model.runOpacity);
    uint32_t above = bitsOf(dd, aLo > run) | (bitsOf(dd, aHi > run) << NH);
    if (ends) {  // pieces cut short: the threshold's share of their length, as the scalar model
      HWY_ALIGN double av[N];
      hn::Store(aLo, dd, av), hn::Store(aHi, dd, av + NH);
      for (uint32_t b = ends; b; b &= b - 1) {
        const size_t l = size_t(hwy::Num0BitsBelowLS1Bit_Nonzero32(b));
        const bool over = av[l] > m_.model.runOpacity * fraction[l];
        above = over ? above | (1u << l) : above & ~(1u << l);
      }
    }
    VI state = hn::Load(di, a.state[i]);
    const uint32_t before = bitsOf(di, state == hn::Zero(di)), in = bitsOf(di, state == hn::Set(di, 1));
    const uint32_t starts = add & before & above, stops = add & in & ~above;
    state = hn::IfThenElse(hn::RebindMask(di, maskOf(df, starts)), hn::Set(di, 1), state);
    state = hn::IfThenElse(hn::RebindMask(di, maskOf(df, stops)), hn::Set(di, 2), state);
    hn::Store(state, di, a.state[i]);
    const uint32_t inRun = add & bitsOf(di, state == hn::Set(di, 1)), rest = add & ~inRun;
    const VF mid = hn::Add(start, hn::Mul(hn::Set(df, 0.5f), length));
    const VD dLo = low(mid), dHi = high(mid);
    // Adds v (two halves) into p[lanes] for the lanes of `lanes`.
    const auto addInto = [&](double* p, uint32_t lanes, VD vLo, VD vHi) {
      const MD mLo = lowMask(lanes), mHi = highMask(lanes);
      const VD pLo = hn::Load(dd, p), pHi = hn::Load(dd, p + NH);
      hn::Store(hn::IfThenElse(mLo, hn::Add(pLo, vLo), pLo), dd, p);
      hn::Store(hn::IfThenElse(mHi, hn::Add(pHi, vHi), pHi), dd, p + NH);
    };
    if (inRun) {
      const MD mLo = lowMask(inRun), mHi = highMask(inRun);
      hn::Store(hn::IfThenElse(mLo, nLo, hn::Load(dd, a.runT[i])), dd, a.runT[i]);
      hn::Store(hn::IfThenElse(mHi, nHi, hn::Load(dd, a.runT[i] + NH)), dd, a.runT[i] + NH);
      addInto(a.runW[i], inRun, aLo, aHi);
      addInto(a.runS[i], inRun, hn::Mul(aLo, dLo), hn::Mul(aHi, dHi));
    }
    if (rest) {
      addInto(a.restW[i], rest, aLo, aHi);
      addInto(a.restS[i], rest, hn::Mul(aLo, dLo), hn::Mul(aHi, dHi));
    }
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    const VF u = hn::Mul(hn::Sub(x, hn::Set(df, m_.model.nodes[i])), hn::Set(df, m_.model.nodeScale));
    const VF up = hn::Min(hn::Max(u, zero), one), down = hn::Min(hn::Max(hn::Neg(u), zero), one);
    addInto(a.up[i], add, hn::Mul(seenLo, low(up)), hn::Mul(seenHi, high(up)));
    addInto(a.down[i], add, hn::Mul(seenLo, low(down)), hn::Mul(seenHi, high(down)));
  }
  (void)i, (void)addLo, (void)addHi, (void)aLo, (void)aHi, (void)seenLo, (void)seenHi, (void)nLo, (void)nHi, (void)x,
      (void)start, (void)length, (void)ends, (void)fraction;
}

// --- a tile ---------------------------------------------------------------------

// The rays of a tile's pixels, N at a time: Camera::ray, the index-space
// direction and the two clipRay of Marcher::march (the whole domain, then
// this renderer's region), operation for operation, so bit for bit (this
// file has no FMA). One pass per tile in vectors costs less than one ray at a
// time where a lane is refilled (bench_renderer).
template <class DF>
struct TileRays {
  std::vector<float> d[3], inv[3], world[3], tg0, tg1, tb0, tb1;
  std::vector<uint8_t> hit;  // both clips keep some of the ray

  // `x`, `y`: the pixels, padded to a multiple of N.
  void compute(const Camera& cam, Vec3f o, Vec3f spacing, const Bounds3f& domain, const Bounds3f& owned,
               const std::vector<int32_t>& x, const std::vector<int32_t>& y) {
    using VF = hn::Vec<DF>;
    const DF df;
    const hn::RebindToSigned<DF> di;
    constexpr size_t N = hn::MaxLanes(DF());
    const size_t n = x.size();
    for (auto* v : {&d[0], &d[1], &d[2], &inv[0], &inv[1], &inv[2], &world[0], &world[1], &world[2], &tg0, &tg1, &tb0, &tb1})
      v->resize(n);
    hit.resize(n);
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f), two = hn::Set(df, 2.0f), half = hn::Set(df, 0.5f);
    const VF side = hn::Set(df, float(std::min(cam.width(), cam.height()))), tanHalf = hn::Set(df, cam.tanHalf());
    const VF width = hn::Set(df, float(cam.width())), height = hn::Set(df, float(cam.height()));
    const Vec3f f = cam.forward(), r = cam.right(), u = cam.up();
    // clipRay of one box.
    const auto clip = [&](const VF* dv, const VF* iv, const Bounds3f& box, VF& t0, VF& t1) {
      t0 = zero, t1 = hn::Set(df, std::numeric_limits<float>::max());
      auto miss = hn::Lt(zero, zero);  // none
      for (int a = 0; a < 3; ++a)
        clipAxis<DF>(hn::Set(df, o[a]), dv[a], iv[a], hn::Set(df, box.lo[a]), hn::Set(df, box.hi[a]), t0, t1, miss);
      return hn::AndNot(miss, t0 <= t1);
    };
    for (size_t i = 0; i < n; i += N) {
      const VF px = hn::ConvertTo(df, hn::LoadU(di, x.data() + i)), py = hn::ConvertTo(df, hn::LoadU(di, y.data() + i));
      const VF su = hn::Mul(hn::Div(hn::Sub(hn::Mul(two, hn::Add(px, half)), width), side), tanHalf);
      const VF sv = hn::Mul(hn::Div(hn::Sub(height, hn::Mul(two, hn::Add(py, half))), side), tanHalf);
      VF w[3], dv[3], iv[3];
      for (int a = 0; a < 3; ++a) w[a] = hn::Add(hn::Add(hn::Set(df, f[a]), hn::Mul(hn::Set(df, r[a]), su)), hn::Mul(hn::Set(df, u[a]), sv));
      const VF len = hn::Sqrt(hn::Add(hn::Add(hn::Mul(w[0], w[0]), hn::Mul(w[1], w[1])), hn::Mul(w[2], w[2])));
      const auto positive = len > zero;
      for (int a = 0; a < 3; ++a) {
        w[a] = hn::IfThenElseZero(positive, hn::Div(w[a], len));
        dv[a] = hn::Div(w[a], hn::Set(df, spacing[a]));
        iv[a] = hn::IfThenElseZero(hn::Not(dv[a] == zero), hn::Div(one, dv[a]));
        hn::StoreU(w[a], df, world[a].data() + i);
        hn::StoreU(dv[a], df, d[a].data() + i);
        hn::StoreU(iv[a], df, inv[a].data() + i);
      }
      VF a0, a1, b0, b1;
      const auto kept = hn::And(clip(dv, iv, domain, a0, a1), clip(dv, iv, owned, b0, b1));
      hn::StoreU(a0, df, tg0.data() + i), hn::StoreU(a1, df, tg1.data() + i);
      hn::StoreU(b0, df, tb0.data() + i), hn::StoreU(b1, df, tb1.data() + i);
      const auto bits = hn::RebindMask(di, kept);
      HWY_ALIGN int32_t k[N];
      hn::Store(hn::IfThenElseZero(bits, hn::Set(di, 1)), di, k);
      for (size_t l = 0; l < N; ++l) hit[i + l] = uint8_t(k[l]);
    }
  }
};

// The rays of `tile` (pixels x0..x1, y0..y1), in packets of 4 x (N / 4)
// pixels; a lane whose ray is done takes the next ray of the tile, so the
// lanes stay busy. `rays` (row-major over the tile, initialised by the caller)
// receives each ray's accumulators. As Marcher::march, for every pixel: with
// clipping, a lane marches its ray's kept spans one after the other, its
// accumulators carried from one to the next, until the ray terminates.
template <class DF, class Access, class Model>
void marchTileWith(const march::Marcher<Access, Model>& m, const simd::PacketTables& tables, const Camera& cam,
                   Vec3f voxelZero, const Rect2i& tile, typename Model::Ray* rays, RenderStats& st) {
  using Packet = PacketMarcher<DF, Access, Model>;
  constexpr size_t N = Packet::N;
  constexpr int bw = 4, bh = int(N) / 4;
  // The tile's pixels in block order, so that the lanes of a packet are
  // neighbours: their image coordinates, padded to a multiple of N.
  thread_local std::vector<int32_t> orderX, orderY;
  thread_local TileRays<DF> tileRays;
  orderX.clear(), orderY.clear();
  const int w = tile.width(), h = tile.height();
  const size_t pixels = size_t(w) * size_t(h);
  for (int by = 0; by < h; by += bh)
    for (int bx = 0; bx < w; bx += bw)
      for (int y = by; y < std::min(h, by + bh); ++y)
        for (int x = bx; x < std::min(w, bx + bw); ++x) orderX.push_back(tile.x0 + x), orderY.push_back(tile.y0 + y);
  while (orderX.size() % N) orderX.push_back(tile.x0), orderY.push_back(tile.y0);
  const Vec3f spacing = m.vol.info().spacing;
  const Vec3f origin = (cam.eye() - voxelZero) / spacing;  // every ray's, in index space
  tileRays.compute(cam, origin, spacing, m.s.domain, m.s.ownedRegion, orderX, orderY);

  // A lane's ray: its pixel (-1: none) and the spans of it still to march.
  struct LaneRay {
    int pixel = -1;
    Vec3f o, d, inv, dirWorld;
    float tg0 = 0, ta = 0, tb = 0;
    size_t span = 0;
  };
  thread_local std::vector<RaySpan> laneSpans[N];
  LaneRay lane[N];
  const ClipRegion* clip = m.fx.clip;
  // Starts lane l on the next span of its ray that has pieces; false when none is left.
  const auto nextSpan = [&](Packet& packet, size_t l) {
    LaneRay& r = lane[l];
    const std::vector<RaySpan>& spans = laneSpans[l];
    while (r.span < spans.size()) {
      const RaySpan sp = spans[r.span++];
      if (!(sp.t1 > r.ta && sp.t0 < r.tb)) continue;
      if (packet.startInterval(l, r.o, r.d, r.inv, r.dirWorld, r.tg0, sp.t0, sp.t1, std::max(r.ta, sp.t0),
                               std::min(r.tb, sp.t1)))
        return true;
    }
    return false;
  };

  Packet packet(m, tables);
  size_t next = 0;
  constexpr uint32_t kAll = N >= 32 ? ~0u : (1u << N) - 1;
  for (;;) {
    for (uint32_t idle = ~packet.active() & kAll; idle; idle &= idle - 1) {
      const size_t l = size_t(hwy::Num0BitsBelowLS1Bit_Nonzero32(idle));
      LaneRay& r = lane[l];
      if (r.pixel >= 0) {
        // Its span is done: the next one, unless the ray has terminated.
        if (!(packet.terminated() & (1u << l)) && nextSpan(packet, l)) continue;
        packet.storeRay(l, rays[r.pixel]);
        r.pixel = -1;
      }
      while (next < pixels) {
        const size_t i = next++;
        if (!tileRays.hit[i]) continue;
        const int pixel = (orderY[i] - tile.y0) * w + (orderX[i] - tile.x0);  // row-major in the tile
        const TileRays<DF>& tr = tileRays;
        r.o = origin, r.d = {tr.d[0][i], tr.d[1][i], tr.d[2][i]}, r.inv = {tr.inv[0][i], tr.inv[1][i], tr.inv[2][i]};
        r.dirWorld = {tr.world[0][i], tr.world[1][i], tr.world[2][i]};
        const float tg0 = tr.tg0[i], tg1 = tr.tg1[i], tb0 = tr.tb0[i], tb1 = tr.tb1[i];
        ++st.rays;
        ++st.packetRays;
        r.tg0 = tg0, r.ta = std::max(tb0, tg0), r.tb = std::min(tb1, tg1), r.span = 0;
        std::vector<RaySpan>& spans = laneSpans[l];
        if (clip) {
          // The kept spans of the whole ray, as Marcher::march counts them.
          clip->keptSpans(r.o, r.d, tg0, tg1, spans);
          float kept = 0;
          for (const RaySpan& sp : spans) kept += std::max(0.0f, std::min(sp.t1, r.tb) - std::max(sp.t0, r.ta));
          st.clippedSamples += uint64_t(std::max(0.0f, std::round((r.tb - r.ta - kept) / m.s.dt)));
        } else {
          spans.assign(1, RaySpan{tg0, tg1});
        }
        packet.setRay(l, rays[pixel]);
        if (!nextSpan(packet, l)) continue;  // nothing to add: the ray keeps its start
        r.pixel = pixel;
        break;
      }
    }
    if (!packet.active()) break;
    // Back to the refill once a lane is done while rays wait (measured against
    // refilling below half: bench_renderer); else until every lane is (then
    // the refill starts the next spans of clipped rays, if any).
    packet.march(next < pixels ? N : 1, st);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace farm
HWY_AFTER_NAMESPACE();
#endif  // vector targets

#endif  // FARM_RENDER_PACKET_MARCHER_INL_H_
