// The model over lanes: classify a piece, shade it, composite it, composite a
// surface hit (march_frame.h has the models' parameters). Written once over a
// width and a mask of lanes (lanes-inl.h): the scalar reference runs it on
// one lane, the packets on 4, 8 or 16, with the same float and double
// operations in the same order (the translation units have no FMA).
//
// Colour: premultiplied colour in float, transmittance in double (two halves
// of the lanes), as march::ColorModel::Ray. Point classification looks up the
// frame's tables (packet_tables.h); pre-integration integrates the segment
// from the prefix table in double. Pieces cut by an interval's ends are
// classified per lane by the scalar classification (libm's expm1 and log1p),
// at every width. Maps: one transmittance per map and lane.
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
    const auto lerpedAt = [&](const At& a) {
      Prefix q;
      const auto lerp = [&](VD t0, VD t1) { return hn::Add(t0, hn::Mul(hn::Sub(t1, t0), a.u)); };
      if constexpr (kColour) {
        VD e[8];
        entryRows(table, a.i, e);
        q.p = lerp(e[0], e[4]), q.r = lerp(e[1], e[5]), q.g = lerp(e[2], e[6]), q.b = lerp(e[3], e[7]);
      } else {
        const VL i4 = hn::ShiftLeft<2>(a.i);
        q.p = lerp(W::gather(table, i4), W::gather(table + 4, i4));
      }
      return q;
    };
    const At F = at(xf), B = at(xb);
    const Prefix front = lerpedAt(F), back = lerpedAt(B);
    const VD dx = hn::Sub(xb, xf);
    const VD dp = hn::Sub(back.p, front.p);
    const VD vox = hn::Set(dd, voxels);
    Segment s;
    s.depth = hn::Div(hn::Mul(vox, dp), dx);
    const MD hasDepth = hn::Abs(dp) > zero;
    s.depth = hn::IfThenElseZero(hasDepth, s.depth);
    if constexpr (kColour) {
      // One division for the three channels (the quotients within an ulp of
      // double, then rounded to float as Color).
      const VD inv = hn::Div(one, hn::IfThenElse(hasDepth, dp, one));
      const auto colour = [&](VD kb, VD kf) { return W::toFloatValues(hn::Mul(hn::Sub(kb, kf), inv)); };
      s.r = colour(back.r, front.r), s.g = colour(back.g, front.g), s.b = colour(back.b, front.b);
    }
    // Degenerate segments (|x_b - x_f| below kDegenerate): the point limit at the float midpoint.
    const MD degenerate = hn::And(mask, hn::Abs(dx) < hn::Set(dd, PreIntegratedTable::kDegenerate));
    if (!hn::AllFalse(dd, degenerate)) {
      const MD inRange = hn::And(degenerate, hn::And(xm >= zero, xm <= one));
      // entryOf(x) = min(int(x * 4095f), 4094): the product in float.
      const VD fm = W::toFloatValues(hn::Mul(xm, hn::Set(dd, double(kE - 1))));
      hn::Vec<DIH> im = hn::Min(hn::DemoteTo(dih, hn::IfThenElseZero(inRange, fm)), hn::Set(dih, kE - 2));
      const VL i = hn::ShiftLeft<2>(hn::IfThenElseZero(hn::RebindMask(dl, inRange), hn::PromoteTo(dl, im)));
      const VD p0 = W::gather(table, i), p1 = W::gather(table + 4, i);
      const VD dpp = hn::Sub(p1, p0);
      const MD positive = hn::And(inRange, dpp > zero);
      const VD depth = hn::Mul(hn::Mul(vox, dpp), hn::Set(dd, double(kE - 1)));
      s.depth = hn::IfThenElse(degenerate, hn::IfThenElseZero(positive, depth), s.depth);
      if constexpr (kColour) {
        const VD safe = hn::IfThenElse(positive, dpp, one);
        const auto colour = [&](int ch) {
          const double* k = table + 1 + ch;
          return W::toFloatValues(hn::Div(hn::Sub(W::gather(k + 4, i), W::gather(k, i)), safe));
        };
        s.r = hn::IfThenElse(degenerate, colour(0), s.r);
        s.g = hn::IfThenElse(degenerate, colour(1), s.g);
        s.b = hn::IfThenElse(degenerate, colour(2), s.b);
      }
    }
    return s;
  }
  // Entries i and i + 1 of the pre-integrated prefix table (P, Kr, Kg, Kb
  // each) for every lane of a half: e[0..3] of entry i, e[4..7] of entry i +
  // 1. One 64-byte row per lane, transposed, where the instruction set has it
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
    const VL i4 = hn::ShiftLeft<2>(i);
    for (int k = 0; k < 8; ++k) e[k] = W::gather(table + k, i4);
  }
  // PreIntegratedClassify::at: opacity 1 - exp(-depth), 0 where depth <= 0;
  // of the depth's float value, in float: every lane at once, at half the
  // cost of expm1 in double (a float opacity is what a point sample has).
  static HWY_INLINE Doubles opacityOf(const Doubles& depth) {
    const DF df;
    const VF d = W::toFloats(depth);
    const MF positive = d > hn::Zero(df);
    return W::toDoubles(hn::IfThenElseZero(positive, hn::Neg(hn::Expm1(df, hn::Neg(hn::IfThenElseZero(positive, d))))));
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
    const MF sm = W::maskOf(df, sample);
    const VF x = hn::Load(df, P.x);
    VF r, g, b;        // premultiplied colour of the step
    Doubles alpha;     // its opacity
    VF cr, cg, cb;     // straight colour (shading)
    if constexpr (Model::kPreIntegrated) {
      const double voxels = cls.pre->step();
      const VF xf = hn::Load(df, P.xf), xb = hn::Load(df, P.xb);
      Doubles sr, sg, sb, depth;
      for (size_t h = 0; h < kHalves; ++h) {
        const MD hm = W::halfMask(h, sample);
        // x = 0.5f * (xf + xb), the midpoint as segment() takes it.
        const auto seg = C::template segmentHalf<true>(*cls.pre, W::half(h, xf), W::half(h, xb), W::half(h, x), hm, voxels);
        depth.h[h] = hn::IfThenElseZero(hm, seg.depth);
        sr.h[h] = seg.r, sg.h[h] = seg.g, sb.h[h] = seg.b;
      }
      alpha = C::opacityOf(depth);
      cr = W::toFloats(sr), cg = W::toFloats(sg), cb = W::toFloats(sb);
      // StepSample{float(colour * a)}
      r = premultiplied(cr, alpha), g = premultiplied(cg, alpha), b = premultiplied(cb, alpha);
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
    if (ends) {
      // Pieces cut short by the interval's ends: the scalar classification,
      // exactly. Point lookups are the vectors' already (bit for bit): only
      // their shortening (libm) is left to do per lane.
      HWY_ALIGN float rs[N], gs[N], bs[N];
      HWY_ALIGN double a[N];
      hn::Store(r, df, rs), hn::Store(g, df, gs), hn::Store(b, df, bs);
      W::storeDoubles(alpha, a);
      for (uint32_t e = ends; e; e &= e - 1) {
        const size_t l = W::lowestLane(e);
        StepSample q;
        if constexpr (Model::kPreIntegrated) q = cls.at({P.x[l], P.xf[l], P.xb[l]}, P.fraction[l]);
        else q = march::shortened({rs[l], gs[l], bs[l], a[l]}, P.fraction[l]);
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
    const MF sm = W::maskOf(df, sample);
    const VD stop = hn::Set(dd, m_.stopT), zero = hn::Zero(dd);
    const VF x = hn::Load(df, P.x);
    MD in[kHalves];
    for (size_t h = 0; h < kHalves; ++h) in[h] = W::halfMask(h, sample);
    typename C::Entry e;
    Doubles xf, xb, xm;
    if constexpr (Model::kPreIntegrated) {
      xf = W::toDoubles(hn::Load(df, P.xf)), xb = W::toDoubles(hn::Load(df, P.xb)), xm = W::toDoubles(x);
    } else {
      e = C::entryOf(x, sm);
    }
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
        const double voxels = maps[i].pre->step();
        Doubles depth;
        for (size_t h = 0; h < kHalves; ++h)
          depth.h[h] = C::template segmentHalf<false>(*maps[i].pre, xf.h[h], xb.h[h], xm.h[h], open[h], voxels).depth;
        a = C::opacityOf(depth);
      } else {
        a = W::toDoubles(C::lerped(tables_.alpha[size_t(i)].data(), e));
      }
      if (ends) {
        HWY_ALIGN double as[N];
        W::storeDoubles(a, as);
        for (uint32_t b = ends; b; b &= b - 1) {
          const size_t l = W::lowestLane(b);
          if constexpr (Model::kPreIntegrated) as[l] = maps[i].at({P.x[l], P.xf[l], P.xb[l]}, P.fraction[l]).alpha;
          else as[l] = march::shortened({0, 0, 0, as[l]}, P.fraction[l]).alpha;  // the lookup is the vectors'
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
