// The model over lanes: classify a piece, shade it, composite it, composite a
// surface hit (march_frame.h has the models' parameters). Written once over a
// width and a mask of lanes (lanes-inl.h): the scalar reference runs it on
// one lane, the packets on 4, 8 or 16, with the same float and double
// operations in the same order (the translation units have no FMA).
//
// Colour: premultiplied colour in float, transmittance in double (two halves
// of the lanes), as march::ColorModel::Ray. Point classification looks up the
// frame's tables (packet_tables.h); pre-integration integrates the segment
// from the table's rows in float, every lane at once (preintegrated_table.h),
// pieces cut by an interval's ends too (of their share of the length).
// Point pieces cut short are shortened per lane as the scalar classification
// does it (libm's expm1 and log1p), at every width. Maps: one transmittance
// per map and lane.
#if defined(FARM_RENDER_MARCHER_MODEL_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef FARM_RENDER_MARCHER_MODEL_INL_H_
#undef FARM_RENDER_MARCHER_MODEL_INL_H_
#else
#define FARM_RENDER_MARCHER_MODEL_INL_H_
#endif

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "farm/render/lanes-inl.h"
#include "farm/render/march_frame.h"
#include "farm/render/packet_tables.h"
#include "farm/render/volume_fetch-inl.h"
#include "hwy/contrib/math/math-inl.h"
#include "hwy/highway.h"

HWY_BEFORE_NAMESPACE();
namespace farm {
namespace HWY_NAMESPACE {

// What the loop counts while it marches (added to MarchCounters when it returns).
struct StepCounters {
  uint64_t samples = 0, skipped = 0, visited = 0, gradients = 0, early = 0, shadows = 0, steps = 0;
};

// The pieces one step sampled, for the model to classify and composite in
// the next (packet_marcher-inl.h pipelines the two).
template <size_t N>
struct PendingPieces {
  HWY_ALIGN float x[N], xf[N], xb[N];   // normalised values: midpoint, front, back
  HWY_ALIGN float px[N], py[N], pz[N];  // the midpoint, clamped (index space: gradient, shadows)
  HWY_ALIGN float gx[N], gy[N], gz[N];  // the world gradient (trilinear slopes, or the channel's)
  HWY_ALIGN float start[N], length[N];  // the piece (maps' depth)
  HWY_ALIGN int32_t k[N];               // its segment on the ray's grid (taps)
  double fraction[N];                   // of a whole segment, for pieces cut by an interval's end
};

// The surface hits one step took, one per lane at most, composited in the next.
template <size_t N>
struct PendingHits {
  HWY_ALIGN float nx[N], ny[N], nz[N];  // world normal
  HWY_ALIGN float r[N], g[N], b[N];     // straight colour
  HWY_ALIGN float px[N], py[N], pz[N];  // index-space point (shadows)
  HWY_ALIGN double opacity[N];
};

// A tap on the colour model (march_frame.h, docs/rendering.md "Taps"): a
// specialisation for a tap type T has reset(l), load(l, const T::Ray&) and
// store(l, T::Ray&) for lane l's accumulators, and add(P, lanes, r, g, b,
// alpha) for the pieces of `lanes` the model composites (P.k their segments,
// r, g, b, alpha their shaded premultiplied colour and opacity). NoTap: off.
template <class DF, class Tap>
struct TapLanes;
template <class DF>
struct TapLanes<DF, march::NoTap> {};

// --- classification -------------------------------------------------------------

template <class DF>
struct Classification {
  using W = Lanes<DF>;
  using VF = typename W::VF;
  using VI = typename W::VI;
  using DI = typename W::DI;
  using VD = typename W::VD;
  using MF = typename W::MF;
  using MD = typename W::MD;
  using VL = typename W::VL;
  using DD = typename W::DD;
  using DL = typename W::DL;
  using DIH = typename W::DIH;
  using Doubles = typename W::Doubles;
  static constexpr size_t N = W::N, NH = W::NH, kHalves = W::kHalves;

  // Where a normalised value falls in a 4096-entry table (TransferTable::lookup's index and weight).
  struct Entry {
    VI i;   // entry, interpolated towards i + 1
    VF t;   // weight of i + 1
    MF ok;  // not empty space (and a lane asked for)
  };
  static HWY_INLINE Entry entryOf(VF x, MF mask) {
    const DF df;
    const typename W::DI di;
    const MF inRange =
        hn::And(x >= hn::Set(df, -TransferTable::kRangeSlack), x <= hn::Set(df, 1 + TransferTable::kRangeSlack));
    const VF one = hn::Set(df, 1.0f);
    const VF c = hn::IfThenElseZero(x > hn::Zero(df), hn::IfThenElse(x < one, x, one));  // NaN -> 0
    const VF f = hn::Mul(c, hn::Set(df, float(TransferTable::kEntries - 1)));
    Entry e;
    e.i = hn::Min(hn::ConvertTo(di, f), hn::Set(di, TransferTable::kEntries - 2));
    e.t = hn::Sub(f, hn::ConvertTo(df, e.i));
    e.ok = hn::And(mask, inRange);  // i is inside the table for every lane (NaN -> 0)
    return e;
  }
  // Entry i interpolated towards i + 1 in an array of the table's floats (0 where !e.ok).
  static HWY_INLINE VF lerped(const float* table, const Entry& e) {
    VF a, b;
    W::gatherPair(table, e.i, a, b);
    return hn::IfThenElseZero(e.ok, hn::Add(a, hn::Mul(hn::Sub(b, a), e.t)));
  }
  // TransferTable::color (straight, for shading): lerp(Color a, Color b, t) = a (1 - t) + b t.
  static HWY_INLINE VF straight(const float* table, const Entry& e) {
    const DF df;
    VF a, b;
    W::gatherPair(table, e.i, a, b);
    return hn::Add(hn::Mul(a, hn::Sub(hn::Set(df, 1.0f), e.t)), hn::Mul(b, e.t));
  }

  // Pre-integration (PreIntegratedTable::segment, its float evaluation from
  // the table's rows) over every lane at once: optical depth and, when
  // kColour, the mean straight colour. `scale`: each lane's length in voxels
  // times kEntries - 1 (lengthScale). Lanes outside `mask` give 0 depth.
  struct Segment {
    VF depth;
    VF r, g, b;  // straight mean colour
  };
  // float(voxels (kEntries - 1)) per lane; the lanes of `cut` (pieces cut
  // short by an interval's end) of `fraction` of that length: a segment's
  // depth is proportional to its length for the same end values.
  static HWY_INLINE VF lengthScale(double voxels, uint32_t cut, const double* fraction) {
    const DF df;
    constexpr double kScale = double(PreIntegratedTable::kEntries - 1);
    if (!cut) return hn::Set(df, float(voxels * kScale));
    HWY_ALIGN float s[N];
    hn::Store(hn::Set(df, float(voxels * kScale)), df, s);
    for (uint32_t e = cut; e; e &= e - 1) {
      const size_t l = W::lowestLane(e);
      s[l] = float(voxels * fraction[l] * kScale);
    }
    return hn::Load(df, s);
  }
  template <bool kColour>
  static HWY_INLINE Segment segment(const PreIntegratedTable& pre, VF xf, VF xb, MF mask, VF scale) {
    const DF df;
    const DI di;
    constexpr int kE = PreIntegratedTable::kEntries;
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    // A NaN end makes the segment empty; the others are ordered.
    const MF valid = hn::And(mask, hn::And(xf == xf, xb == xb));
    const VF rawLo = hn::Min(xf, xb), rawHi = hn::Max(xf, xb);
    // Entry and fraction of each end, clamped to [0, 1]: f = 4096 c - c, its
    // fraction (4096 c - i) - c with one rounding (4096 c and 4096 c - i are
    // exact), kept in [0, 1] where f rounded onto the next entry's start.
    struct At {
      VI i;
      VF u;
    };
    const auto at = [&](VF x) {
      const VF c = hn::IfThenElseZero(x > zero, hn::IfThenElse(x < one, x, one));
      const VF t = hn::Mul(c, hn::Set(df, float(kE)));
      At a;
      a.i = hn::Min(hn::ConvertTo(di, hn::Sub(t, c)), hn::Set(di, kE - 2));
      a.u = hn::Min(hn::Max(hn::Sub(hn::Sub(t, hn::ConvertTo(df, a.i)), c), zero), one);
      return a;
    };
    const At lo = at(rawLo), hi = at(rawHi);
    // The length outside [0, 1], in entries.
    const VF extra = hn::Mul(hn::Set(df, float(kE - 1)),
                             hn::Add(hn::IfThenElseZero(rawLo < zero, hn::Neg(rawLo)),
                                     hn::IfThenElseZero(rawHi > one, hn::Sub(rawHi, one))));
    constexpr int kChannels = kColour ? 4 : 1;
    VF ql[12], qh[12];  // the rows' (high, low, inc) of P (and Kr, Kg, Kb): index 4 field + channel
    rowsAt<kChannels>(pre.rows(), lo.i, ql);
    rowsAt<kChannels>(pre.rows(), hi.i, qh);
    const MF same = hn::RebindMask(df, lo.i == hi.i);
    const MF sameWhole = hn::And(same, extra == zero);
    const MF wholeEntries = hn::RebindMask(df, hi.i > hn::Add(lo.i, hn::Set(di, 1)));  // else that part is exactly 0
    const VF oneMinusLo = hn::Sub(one, lo.u), s = hn::Sub(hi.u, lo.u);
    constexpr int H = PreIntegratedTable::kHigh, L = PreIntegratedTable::kLow, I = PreIntegratedTable::kInc;
    VF num[4];
    for (int c = 0; c < kChannels; ++c) {
      // The whole entries' part, P(i_hi) - P(i_lo + 1), from the float pairs.
      const VF whole = hn::IfThenElseZero(
          wholeEntries, hn::Add(hn::Sub(hn::Sub(qh[H + c], ql[H + c]), ql[I + c]), hn::Sub(qh[L + c], ql[L + c])));
      const VF across = hn::Add(hn::Add(whole, hn::Mul(oneMinusLo, ql[I + c])), hn::Mul(hi.u, qh[I + c]));
      num[c] = hn::IfThenElse(sameWhole, ql[I + c], hn::IfThenElse(same, hn::Mul(s, ql[I + c]), across));
    }
    const VF acrossLength =
        hn::Add(hn::Add(hn::ConvertTo(df, hn::Sub(hn::Sub(hi.i, lo.i), hn::Set(di, 1))), oneMinusLo), hi.u);
    const VF den = hn::IfThenElse(sameWhole, one, hn::Add(hn::IfThenElse(same, s, acrossLength), extra));
    const MF has = hn::And(valid, num[0] > zero);
    Segment sg;
    const VF depth = hn::Div(hn::Mul(scale, num[0]), hn::IfThenElse(has, den, one));
    sg.depth = hn::IfThenElseZero(has, depth);
    if constexpr (kColour) {
      const VF inv = hn::Div(one, hn::IfThenElse(has, num[0], one));
      sg.r = hn::Mul(num[1], inv), sg.g = hn::Mul(num[2], inv), sg.b = hn::Mul(num[3], inv);
    }
    return sg;
  }
  // Entry i's row of the table for every lane: q[4 field + channel] for the
  // fields high, low and inc (PreIntegratedTable::rows) and the first
  // kChannels channels. Where the instruction set has it and all four
  // channels are wanted, one 64-byte row per lane, transposed (AVX-512: 16
  // loads and 60 shuffles; AVX2: 16 loads, 36 shuffles; SSE4: 12 loads, 24
  // shuffles); else gathered.
  template <int kChannels>
  static HWY_INLINE void rowsAt(const float* rows, VI i, VF* q) {
    constexpr int kRow = PreIntegratedTable::kRowFloats;
    static_assert(PreIntegratedTable::kHigh == 0 && PreIntegratedTable::kLow == 4 && PreIntegratedTable::kInc == 8,
                  "the transposes take fields 0-2 of a row");
    if constexpr (kChannels == 4 && N > 1) {
      HWY_ALIGN int32_t idx[N];
      hn::Store(i, typename W::DI(), idx);
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
      if constexpr (N == 16) {
        __m512 r[16];
        for (int j = 0; j < 16; ++j) r[j] = _mm512_load_ps(rows + kRow * idx[j]);
        // u[g][c], quarter k: element 4 k + c of rows 4 g .. 4 g + 3.
        __m512 u[4][4];
        for (int g = 0; g < 4; ++g) {
          const __m512 a0 = _mm512_unpacklo_ps(r[4 * g], r[4 * g + 1]), a1 = _mm512_unpackhi_ps(r[4 * g], r[4 * g + 1]);
          const __m512 a2 = _mm512_unpacklo_ps(r[4 * g + 2], r[4 * g + 3]), a3 = _mm512_unpackhi_ps(r[4 * g + 2], r[4 * g + 3]);
          const auto lo = [](__m512 x, __m512 y) {
            return _mm512_castpd_ps(_mm512_unpacklo_pd(_mm512_castps_pd(x), _mm512_castps_pd(y)));
          };
          const auto hi = [](__m512 x, __m512 y) {
            return _mm512_castpd_ps(_mm512_unpackhi_pd(_mm512_castps_pd(x), _mm512_castps_pd(y)));
          };
          u[g][0] = lo(a0, a2), u[g][1] = hi(a0, a2), u[g][2] = lo(a1, a3), u[g][3] = hi(a1, a3);
        }
        for (int c = 0; c < 4; ++c) {
          const __m512 s01 = _mm512_shuffle_f32x4(u[0][c], u[1][c], _MM_SHUFFLE(1, 0, 1, 0));
          const __m512 s23 = _mm512_shuffle_f32x4(u[2][c], u[3][c], _MM_SHUFFLE(1, 0, 1, 0));
          const __m512 t01 = _mm512_shuffle_f32x4(u[0][c], u[1][c], _MM_SHUFFLE(3, 2, 3, 2));
          const __m512 t23 = _mm512_shuffle_f32x4(u[2][c], u[3][c], _MM_SHUFFLE(3, 2, 3, 2));
          q[c] = VF{_mm512_shuffle_f32x4(s01, s23, _MM_SHUFFLE(2, 0, 2, 0))};
          q[4 + c] = VF{_mm512_shuffle_f32x4(s01, s23, _MM_SHUFFLE(3, 1, 3, 1))};
          q[8 + c] = VF{_mm512_shuffle_f32x4(t01, t23, _MM_SHUFFLE(2, 0, 2, 0))};
        }
        return;
      }
#elif HWY_TARGET == HWY_AVX2
      if constexpr (N == 8) {
        // Fields high and low: an 8 x 8 transpose of the rows' first halves.
        __m256 r[8], t[8], s[8];
        for (int j = 0; j < 8; ++j) r[j] = _mm256_load_ps(rows + kRow * idx[j]);
        for (int j = 0; j < 8; j += 2) t[j] = _mm256_unpacklo_ps(r[j], r[j + 1]), t[j + 1] = _mm256_unpackhi_ps(r[j], r[j + 1]);
        for (int h = 0; h < 8; h += 4) {
          s[h + 0] = _mm256_shuffle_ps(t[h], t[h + 2], _MM_SHUFFLE(1, 0, 1, 0));
          s[h + 1] = _mm256_shuffle_ps(t[h], t[h + 2], _MM_SHUFFLE(3, 2, 3, 2));
          s[h + 2] = _mm256_shuffle_ps(t[h + 1], t[h + 3], _MM_SHUFFLE(1, 0, 1, 0));
          s[h + 3] = _mm256_shuffle_ps(t[h + 1], t[h + 3], _MM_SHUFFLE(3, 2, 3, 2));
        }
        for (int c = 0; c < 4; ++c) {
          q[c] = VF{_mm256_permute2f128_ps(s[c], s[c + 4], 0x20)};
          q[4 + c] = VF{_mm256_permute2f128_ps(s[c], s[c + 4], 0x31)};
        }
        // Field inc: rows j and j + 4 in the two halves, then 4 x 4 transposes.
        __m256 a[4];
        for (int j = 0; j < 4; ++j)
          a[j] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(rows + kRow * idx[j] + 8)),
                                      _mm_load_ps(rows + kRow * idx[j + 4] + 8), 1);
        const __m256 t0 = _mm256_unpacklo_ps(a[0], a[1]), t1 = _mm256_unpackhi_ps(a[0], a[1]);
        const __m256 t2 = _mm256_unpacklo_ps(a[2], a[3]), t3 = _mm256_unpackhi_ps(a[2], a[3]);
        q[8] = VF{_mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0))};
        q[9] = VF{_mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2))};
        q[10] = VF{_mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0))};
        q[11] = VF{_mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2))};
        return;
      }
#elif HWY_TARGET == HWY_SSE4
      if constexpr (N == 4) {
        for (int field = 0; field < 3; ++field) {
          __m128 r0 = _mm_load_ps(rows + kRow * idx[0] + 4 * field), r1 = _mm_load_ps(rows + kRow * idx[1] + 4 * field);
          __m128 r2 = _mm_load_ps(rows + kRow * idx[2] + 4 * field), r3 = _mm_load_ps(rows + kRow * idx[3] + 4 * field);
          _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
          q[4 * field] = VF{r0}, q[4 * field + 1] = VF{r1}, q[4 * field + 2] = VF{r2}, q[4 * field + 3] = VF{r3};
        }
        return;
      }
#endif
    }
    const VI at = hn::Mul(i, hn::Set(typename W::DI(), kRow));
    for (int field = 0; field < 3; ++field)
      for (int c = 0; c < kChannels; ++c) q[4 * field + c] = W::gather(rows + 4 * field + c, at);
  }
  // PreIntegratedClassify::at: opacity 1 - exp(-depth), 0 where depth <= 0,
  // in float (a float opacity is what a point sample has).
  static HWY_INLINE VF opacityOf(VF d) {
    const DF df;
    const MF positive = d > hn::Zero(df);
    return hn::IfThenElseZero(positive, hn::Neg(hn::Expm1(df, hn::Neg(hn::IfThenElseZero(positive, d)))));
  }
};

// --- shading: Blinn-Phong with the frame's light (farm/shading/) ------------------

template <class DF>
struct Shading {
  using W = Lanes<DF>;
  using VF = typename W::VF;
  using MF = typename W::MF;

  // x^s for x in [0, ~1], in float (as BlinnPhong::shade's std::pow):
  // squarings for an integer exponent (s = 24: 7 products, relative error
  // within ~25 float roundings, 2e-6), else exp(s log x). In double on half
  // vectors it was 7.6 % of the shaded march (perf), the conversions included.
  static HWY_INLINE VF power(VF x, float s) {
    const DF df;
    const MF positive = x > hn::Zero(df);
    if (s == std::floor(s) && s >= 0 && s <= 64) {
      VF result = hn::Set(df, 1.0f), base = x;
      for (unsigned e = unsigned(s); e; e >>= 1) {
        if (e & 1) result = hn::Mul(result, base);
        base = hn::Mul(base, base);
      }
      return s == 0 ? result : hn::IfThenElseZero(positive, result);
    }
    const VF safe = hn::IfThenElse(positive, x, hn::Set(df, 1.0f));
    return hn::IfThenElseZero(positive, hn::Exp(df, hn::Mul(hn::Set(df, s), hn::Log(df, safe))));
  }
  static HWY_INLINE VF clamp01(VF v) {
    const DF df;
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    return hn::IfThenElse(v < zero, zero, hn::IfThenElse(v > one, one, v));
  }
  static HWY_INLINE VF dot3(VF ax, VF ay, VF az, VF bx, VF by, VF bz) {
    return hn::Add(hn::Add(hn::Mul(ax, bx), hn::Mul(ay, by)), hn::Mul(az, bz));
  }
  // BlinnPhong::shade of straight colour c with the normal (gx, gy, gz)
  // (unnormalised; zero leaves c as it is) and the ray direction w, for the
  // frame's light; `visibility` scales what comes from the light (shadows).
  static HWY_INLINE void shade(const march::Lighting& light, VF& r, VF& g, VF& b, VF gx, VF gy, VF gz, VF wx, VF wy,
                               VF wz, VF visibility) {
    const DF df;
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
      const VF nh = hn::IfThenElseZero(hok, dot3(nx, ny, nz, hn::Div(hx, hs), hn::Div(hy, hs), hn::Div(hz, hs)));
      ndh = hn::IfThenElseZero(ndl > zero, hn::Max(zero, nh));
    }
    const VF spec = hn::Mul(hn::Set(df, P.ks), power(ndh, P.shininess));
    const VF kdl = hn::Mul(hn::Set(df, P.kd), ndl);
    const VF ka = hn::Set(df, P.ka);
    const auto channel = [&](VF c, float radiance) {
      // L = radiance x visibility, as BlinnPhong::shade's light.radiance * visibility.
      const VF Lc = hn::Mul(hn::Set(df, radiance), visibility);
      return hn::IfThenElse(lit, clamp01(hn::Add(hn::Mul(c, hn::Add(ka, hn::Mul(kdl, Lc))), hn::Mul(spec, Lc))), c);
    };
    r = channel(r, L.r), g = channel(g, L.g), b = channel(b, L.b);
  }
};

// --- the colour model ---------------------------------------------------------------

template <class DF, class Model>
class ColourLanes {
 public:
  using W = Lanes<DF>;
  using C = Classification<DF>;
  using S = Shading<DF>;
  using VF = typename W::VF;
  using VD = typename W::VD;
  using MF = typename W::MF;
  using MD = typename W::MD;
  using DD = typename W::DD;
  using Doubles = typename W::Doubles;
  static constexpr size_t N = W::N, NH = W::NH, kHalves = W::kHalves;

  // The accumulators in registers while the loop steps, in acc_ between
  // calls (lanes change rays only between calls).
  struct Regs {
    VF r, g, b;
    Doubles T;
  };

  ColourLanes(const Model& m, const simd::PacketTables& tables) : m_(m), tables_(tables) {}

  static constexpr bool kTap = Model::TapType::kOn;

  void reset(size_t l) {
    acc_.r[l] = acc_.g[l] = acc_.b[l] = 0;
    acc_.T[l] = 1;
    if constexpr (kTap) tap_.reset(l);
  }
  void store(size_t l, typename Model::Ray& r) const {
    r.r = acc_.r[l], r.g = acc_.g[l], r.b = acc_.b[l], r.T = acc_.T[l];
    if constexpr (kTap) tap_.store(l, r.tap);
  }
  void load(size_t l, const typename Model::Ray& r) {
    acc_.r[l] = r.r, acc_.g[l] = r.g, acc_.b[l] = r.b, acc_.T[l] = r.T;
    if constexpr (kTap) tap_.load(l, r.tap);
  }
  Regs loadRegs() const {
    const DF df;
    return {hn::Load(df, acc_.r), hn::Load(df, acc_.g), hn::Load(df, acc_.b), W::loadDoubles(acc_.T)};
  }
  void storeRegs(const Regs& R) {
    const DF df;
    hn::Store(R.r, df, acc_.r), hn::Store(R.g, df, acc_.g), hn::Store(R.b, df, acc_.b);
    W::storeDoubles(R.T, acc_.T);
  }

  // Classifies and composites the pieces of `sample` lanes (`ends`: those cut
  // by an interval's end); `gradient(lit, gx, gy, gz)` gives the world-space
  // gradient at the pieces' midpoints for the lanes of `lit`. Returns the lanes
  // whose ray has terminated.
  template <class Pending, class GradientAt>
  HWY_INLINE uint32_t addPieces(const Pending& P, uint32_t sample, uint32_t ends, VF wx, VF wy, VF wz,
                                GradientAt&& gradient, StepCounters& n, Regs& R) const {
    const DF df;
    const DD dd;
    const auto& cls = m_.cls;
    (void)cls;
    const MF sm = W::maskOf(df, sample);
    const VF x = hn::Load(df, P.x);
    VF r, g, b;        // premultiplied colour of the step
    Doubles alpha;     // its opacity
    VF cr, cg, cb;     // straight colour (shading)
    if constexpr (Model::kPreIntegrated) {
      // Whole pieces and pieces cut short alike (`ends`: of their fraction of the length).
      const VF scale = C::lengthScale(cls.pre->step(), ends, P.fraction);
      const auto seg = C::template segment<true>(*cls.pre, hn::Load(df, P.xf), hn::Load(df, P.xb), sm, scale);
      const VF a = C::opacityOf(seg.depth);
      alpha = W::toDoubles(a);
      cr = seg.r, cg = seg.g, cb = seg.b;
      // StepSample{float(colour * a)}: of two floats, the float product is the double product rounded.
      r = hn::Mul(cr, a), g = hn::Mul(cg, a), b = hn::Mul(cb, a);
    } else {
      const typename C::Entry e = C::entryOf(x, sm);
      r = C::lerped(tables_.colour[0].data(), e);
      g = C::lerped(tables_.colour[1].data(), e);
      b = C::lerped(tables_.colour[2].data(), e);
      alpha = W::toDoubles(C::lerped(tables_.alpha[0].data(), e));  // interpolated in float, then widened
      if constexpr (Model::kShaded) {
        // TransferTable::color: the entry of the clamped value (straight() ignores e.ok).
        cr = C::straight(tables_.straight[0].data(), e), cg = C::straight(tables_.straight[1].data(), e);
        cb = C::straight(tables_.straight[2].data(), e);
      }
    }
    if (!Model::kPreIntegrated && ends) {
      // Point pieces cut short by the interval's ends: the lookups are the
      // vectors' already (bit for bit); only their shortening (libm) is left
      // to do per lane, as the scalar classification does it.
      HWY_ALIGN float rs[N], gs[N], bs[N];
      HWY_ALIGN double a[N];
      hn::Store(r, df, rs), hn::Store(g, df, gs), hn::Store(b, df, bs);
      W::storeDoubles(alpha, a);
      for (uint32_t e = ends; e; e &= e - 1) {
        const size_t l = W::lowestLane(e);
        const StepSample q = march::shortened({rs[l], gs[l], bs[l], a[l]}, P.fraction[l]);
        rs[l] = q.r, gs[l] = q.g, bs[l] = q.b, a[l] = q.alpha;
      }
      r = hn::Load(df, rs), g = hn::Load(df, gs), b = hn::Load(df, bs);
      alpha = W::loadDoubles(a);
    }
    const VD zero = hn::Zero(dd);
    MD add[kHalves];
    uint32_t lit = 0;
    for (size_t h = 0; h < kHalves; ++h) {
      add[h] = hn::And(W::halfMask(h, sample), alpha.h[h] > zero);
      lit |= W::halfBits(h, add[h]);
    }
    if constexpr (Model::kShaded) {
      if (lit) {
        n.gradients += W::count(lit);
        VF gx, gy, gz;
        gradient(lit, gx, gy, gz);
        VF vis = hn::Set(df, 1.0f);
        if (m_.shadows) {
          n.shadows += W::count(lit);
          vis = lightVisibility<DF>(*m_.shadows, hn::Load(df, P.px), hn::Load(df, P.py), hn::Load(df, P.pz));
        }
        S::shade(m_.light, cr, cg, cb, gx, gy, gz, wx, wy, wz, vis);
        // float(shaded * alpha), the product in double.
        r = premultiplied(cr, alpha), g = premultiplied(cg, alpha), b = premultiplied(cb, alpha);
      }
    }
    (void)wx, (void)wy, (void)wz, (void)gradient;
    if constexpr (kTap) tap_.add(P, lit, r, g, b, alpha);
    // colour += float(T) * colour of the step (T is 0 in the lanes that add
    // nothing, which adds +0), then T -= T * alpha in double.
    Doubles Tadd;
    for (size_t h = 0; h < kHalves; ++h) Tadd.h[h] = hn::IfThenElseZero(add[h], R.T.h[h]);
    const VF Tf = W::toFloats(Tadd);
    R.r = hn::Add(R.r, hn::Mul(Tf, r));
    R.g = hn::Add(R.g, hn::Mul(Tf, g));
    R.b = hn::Add(R.b, hn::Mul(Tf, b));
    const VD stop = hn::Set(dd, m_.stopT);
    uint32_t done = 0;
    for (size_t h = 0; h < kHalves; ++h) {
      R.T.h[h] = hn::IfThenElse(add[h], hn::Sub(R.T.h[h], hn::Mul(R.T.h[h], alpha.h[h])), R.T.h[h]);
      done |= W::halfBits(h, hn::And(add[h], R.T.h[h] <= stop));
    }
    return done;
  }

  // Composites the surface hits of `hits` lanes (march::ColorModel's hit):
  // shaded like a sample with the hit's normal, T x colour x opacity in
  // double. Returns the lanes whose ray has terminated (an opaque hit, or
  // early termination).
  HWY_INLINE uint32_t addHits(const PendingHits<N>& H, uint32_t hits, VF wx, VF wy, VF wz, StepCounters& n,
                              Regs& R) const {
    const DF df;
    const DD dd;
    VF cr = hn::Load(df, H.r), cg = hn::Load(df, H.g), cb = hn::Load(df, H.b);
    VF vis = hn::Set(df, 1.0f);
    if (m_.shadows) {
      n.shadows += W::count(hits);
      vis = lightVisibility<DF>(*m_.shadows, hn::Load(df, H.px), hn::Load(df, H.py), hn::Load(df, H.pz));
    }
    S::shade(m_.light, cr, cg, cb, hn::Load(df, H.nx), hn::Load(df, H.ny), hn::Load(df, H.nz), wx, wy, wz, vis);
    const Doubles a = W::loadDoubles(H.opacity);
    const Doubles dr = W::toDoubles(cr), dg = W::toDoubles(cg), db = W::toDoubles(cb);
    Doubles ar, ag, ab;
    const VD stop = hn::Set(dd, m_.stopT), one = hn::Set(dd, 1.0);
    uint32_t done = 0;
    MD in[kHalves];
    for (size_t h = 0; h < kHalves; ++h) {
      in[h] = W::halfMask(h, hits);
      // ray.T * double(c) * a, left to right (0 in the other lanes: adds +0)
      const VD T = hn::IfThenElseZero(in[h], R.T.h[h]);
      ar.h[h] = hn::Mul(hn::Mul(T, dr.h[h]), a.h[h]);
      ag.h[h] = hn::Mul(hn::Mul(T, dg.h[h]), a.h[h]);
      ab.h[h] = hn::Mul(hn::Mul(T, db.h[h]), a.h[h]);
      R.T.h[h] = hn::IfThenElse(in[h], hn::Sub(R.T.h[h], hn::Mul(R.T.h[h], a.h[h])), R.T.h[h]);
      done |= W::halfBits(h, hn::And(in[h], hn::Or(hn::Not(R.T.h[h] > stop), a.h[h] >= one)));
    }
    R.r = hn::Add(R.r, W::toFloats(ar));
    R.g = hn::Add(R.g, W::toFloats(ag));
    R.b = hn::Add(R.b, W::toFloats(ab));
    return done;
  }

 private:
  // float(c * alpha), the product in double.
  static HWY_INLINE VF premultiplied(VF c, const Doubles& alpha) {
    Doubles p;
    for (size_t h = 0; h < kHalves; ++h) p.h[h] = hn::Mul(W::half(h, c), alpha.h[h]);
    return W::toFloats(p);
  }

  struct Acc {
    HWY_ALIGN float r[N], g[N], b[N];
    HWY_ALIGN double T[N];
  };
  const Model& m_;
  const simd::PacketTables& tables_;
  Acc acc_{};
  std::conditional_t<kTap, TapLanes<DF, typename Model::TapType>, char> tap_{};
};

// --- the maps model -----------------------------------------------------------------

template <class DF, class Model>
class MapsLanes {
 public:
  using W = Lanes<DF>;
  using C = Classification<DF>;
  using VF = typename W::VF;
  using VI = typename W::VI;
  using VD = typename W::VD;
  using MF = typename W::MF;
  using MD = typename W::MD;
  using DD = typename W::DD;
  using DI = typename W::DI;
  using Doubles = typename W::Doubles;
  static constexpr size_t N = W::N, NH = W::NH, kHalves = W::kHalves;
  static constexpr int kMaps = Model::kMaxMaps;
  struct Regs {};  // the maps' accumulators stay in memory (up to 64 per lane)

  MapsLanes(const Model& m, const simd::PacketTables& tables) : m_(m), tables_(tables), maps_(m.count) {}

  void reset(size_t l) {
    for (int i = 0; i < maps_; ++i) acc_.T[i][l] = 1;
    if constexpr (Model::kWithLayers)
      for (int i = 0; i < maps_; ++i) Model::resetLayers(layers_[l], i);
    acc_.live[l] = maps_;
  }
  // A map ray: its maps in use only, not all kMaxMaps.
  void store(size_t l, typename Model::Ray& r) const {
    for (int i = 0; i < maps_; ++i) r.T[i] = acc_.T[i][l];
    if constexpr (Model::kWithLayers) copyLayers(layers_[l], r.layers);
    r.live = acc_.live[l];
  }
  void load(size_t l, const typename Model::Ray& r) {
    for (int i = 0; i < maps_; ++i) acc_.T[i][l] = r.T[i];
    if constexpr (Model::kWithLayers) copyLayers(r.layers, layers_[l]);
    acc_.live[l] = r.live;
  }
  Regs loadRegs() const { return {}; }
  void storeRegs(const Regs&) {}

  template <class Pending, class GradientAt>
  HWY_INLINE uint32_t addPieces(const Pending& P, uint32_t sample, uint32_t ends, VF, VF, VF, GradientAt&&,
                                StepCounters&, Regs&) {
    const DF df;
    const DD dd;
    const DI di;
    const auto* maps = m_.maps;
    (void)maps;
    const MF sm = W::maskOf(df, sample);
    const VD stop = hn::Set(dd, m_.stopT), zero = hn::Zero(dd);
    const VF x = hn::Load(df, P.x);
    MD in[kHalves];
    for (size_t h = 0; h < kHalves; ++h) in[h] = W::halfMask(h, sample);
    typename C::Entry e;
    VF xf, xb;
    if constexpr (Model::kPreIntegrated) {
      xf = hn::Load(df, P.xf), xb = hn::Load(df, P.xb);
    } else {
      e = C::entryOf(x, sm);
    }
    (void)xf, (void)xb;
    VI live = hn::Load(di, acc_.live);
    for (int i = 0; i < maps_; ++i) {
      double* T = acc_.T[i];
      const Doubles Tm = W::loadDoubles(T);
      MD open[kHalves];
      uint32_t openBits = 0;
      for (size_t h = 0; h < kHalves; ++h) {
        open[h] = hn::And(in[h], Tm.h[h] > stop);  // this map goes on
        openBits |= W::halfBits(h, open[h]);
      }
      if (!openBits) continue;
      if constexpr (!Model::kPreIntegrated) {
        // No open lane's entries reach this map's non-zero opacities: every
        // alpha would be 0 (the scalar classification of cut pieces too), T stays.
        const simd::PacketTables::Support& sup = tables_.support[size_t(i)];
        const uint32_t reach = W::bitsOf(df, e.ok) &
                               W::bitsOf(di, hn::And(e.i > hn::Set(di, sup.first - 1), hn::Set(di, sup.last + 1) > e.i));
        if (!(openBits & reach)) continue;
      }
      Doubles a;
      if constexpr (Model::kPreIntegrated) {
        const VF scale = C::lengthScale(maps[i].pre->step(), ends, P.fraction);
        const VF depth = C::template segment<false>(*maps[i].pre, xf, xb, W::maskOf(df, openBits), scale).depth;
        a = W::toDoubles(C::opacityOf(depth));
      } else {
        a = W::toDoubles(C::lerped(tables_.alpha[size_t(i)].data(), e));
      }
      if (!Model::kPreIntegrated && ends) {
        HWY_ALIGN double as[N];
        W::storeDoubles(a, as);
        for (uint32_t b = ends; b; b &= b - 1) {
          const size_t l = W::lowestLane(b);
          as[l] = march::shortened({0, 0, 0, as[l]}, P.fraction[l]).alpha;  // the lookup is the vectors'
        }
        a = W::loadDoubles(as);
      }
      Doubles Tn;
      uint32_t added = 0, closed = 0;
      MD add[kHalves];
      for (size_t h = 0; h < kHalves; ++h) {
        add[h] = hn::And(open[h], a.h[h] > zero);
        Tn.h[h] = hn::IfThenElse(add[h], hn::Sub(Tm.h[h], hn::Mul(Tm.h[h], a.h[h])), Tm.h[h]);
        added |= W::halfBits(h, add[h]);
        closed |= W::halfBits(h, hn::And(add[h], Tn.h[h] <= stop));
      }
      W::storeDoubles(Tn, T);
      if constexpr (Model::kWithLayers) {
        // Lane by lane in the model's own arithmetic (MapsModel::addLayers): every width alike.
        if (added) {
          HWY_ALIGN double Tb[N], ab[N];
          W::storeDoubles(Tm, Tb), W::storeDoubles(a, ab);
          for (uint32_t b = added; b; b &= b - 1) {
            const size_t l = W::lowestLane(b);
            const float depth = P.start[l] + 0.5f * P.length[l];
            const double fraction = (ends >> l) & 1u ? P.fraction[l] : 1.0;
            m_.addLayers(layers_[l], i, Tb[l], ab[l], T[l], P.x[l], depth, fraction);
          }
        }
      }
      (void)added;
      if (closed) live = hn::Sub(live, hn::IfThenElseZero(hn::RebindMask(di, W::maskOf(df, closed)), hn::Set(di, 1)));
    }
    hn::Store(live, di, acc_.live);
    return sample & W::bitsOf(di, live == hn::Zero(di));
  }

 private:
  struct Acc {
    HWY_ALIGN double T[kMaps][N];
    HWY_ALIGN int32_t live[N];
  };
  template <class L>
  void copyLayers(const L& from, L& to) const {
    std::copy_n(from.runT, maps_, to.runT), std::copy_n(from.runW, maps_, to.runW), std::copy_n(from.runS, maps_, to.runS);
    std::copy_n(from.restW, maps_, to.restW), std::copy_n(from.restS, maps_, to.restS);
    std::copy_n(from.up, maps_, to.up), std::copy_n(from.down, maps_, to.down), std::copy_n(from.state, maps_, to.state);
  }
  const Model& m_;
  const simd::PacketTables& tables_;
  int maps_;
  Acc acc_{};
  // With layers, a ray's MapsModel::Layers per lane (updated lane by lane).
  std::conditional_t<Model::kWithLayers, typename Model::Layers[N], char> layers_{};
};

}  // namespace HWY_NAMESPACE
}  // namespace farm
HWY_AFTER_NAMESPACE();

#endif  // FARM_RENDER_MARCHER_MODEL_INL_H_
