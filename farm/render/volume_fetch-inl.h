// Volume values for the lanes of the inner loop (packet_marcher-inl.h): the
// reconstruction of a frame's sampler (trilinear or nearest, from
// volume_sampler.h) at the lanes' cells, in one time step or two blended, by
// gathers from the brick pool; the value anywhere in the volume (pre-integrated
// ends, central differences); and the trilinear interpolation that the light
// volume's lookup (shadows) shares. At width 1 (the scalar reference) the
// same code reads one lane, with 64-bit pool offsets: the reference has no
// limit on the pool's size.
#if defined(FARM_RENDER_VOLUME_FETCH_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef FARM_RENDER_VOLUME_FETCH_INL_H_
#undef FARM_RENDER_VOLUME_FETCH_INL_H_
#else
#define FARM_RENDER_VOLUME_FETCH_INL_H_
#endif

#include <algorithm>
#include <cstdint>
#include <type_traits>

#include "farm/render/lanes-inl.h"
#include "farm/render/volume_sampler.h"
#include "farm/shading/light_volume.h"
#include "farm/volume/gradient_bricks.h"
#include "hwy/highway.h"

HWY_BEFORE_NAMESPACE();
namespace farm {
namespace HWY_NAMESPACE {

// The reconstruction a sampler declares (volume_sampler.h); a sampler
// without one does not compile here, so none renders as another by accident.
template <class S>
constexpr Interpolation reconstructionOf() {
  return S::kInterpolation;
}

// What the vector code knows of an Access (volume_sampler.h): its steps and
// their sampler. One specialisation per access kind, none by default.
template <class Access>
struct AccessLanes;
template <class S>
struct AccessLanes<OneStep<S>> {
  static constexpr int kSteps = 1;
  static constexpr Interpolation kInterpolation = reconstructionOf<S>();
  static const BrickVolume* step(const OneStep<S>& a, int) { return a.s.v; }
  static float weight(const OneStep<S>&) { return 0; }
};
template <class S>
struct AccessLanes<TwoSteps<S>> {
  static constexpr int kSteps = 2;
  static constexpr Interpolation kInterpolation = reconstructionOf<S>();
  static const BrickVolume* step(const TwoSteps<S>& a, int s) { return s == 0 ? a.a.v : a.b.v; }
  static float weight(const TwoSteps<S>& a) { return a.w; }
};

template <class DF, class Access>
class VolumeFetch {
 public:
  using W = Lanes<DF>;
  using VF = typename W::VF;
  using VI = typename W::VI;
  using DI = typename W::DI;
  static constexpr size_t N = W::N;
  using Traits = AccessLanes<Access>;
  static constexpr int kSteps = Traits::kSteps;
  // A brick's place in a step's pool: the offset of its first voxel, -1 for a
  // brick not stored (it reads as the background). 64 bits at width 1.
  using Offset = std::conditional_t<N == 1, int64_t, int32_t>;

  struct Cells {
    VI cx, cy, cz;
    VF fx, fy, fz;
  };
  // A step's values or one plane of its gradient channel.
  struct Grid {
    const float* pool;   // a brick at its offset (a background brick when nothing is stored)
    const int32_t* ids;  // brick cell -> id, x fastest
    float background;
  };

  // `gradients`: read the steps' gradient channels too (the bricks the frame
  // shades built before its march: BrickVolume::buildGradients).
  VolumeFetch(const Access& access, Vec3f centresHi, bool gradients) : hi_(centresHi) {
    alignas(64) static const float kNothingStored[GradientBricks::kBrickFloats] = {};
    for (int s = 0; s < kSteps; ++s) {
      const BrickVolume& v = *Traits::step(access, s);
      steps_[s] = {v.pool() ? v.pool() : kNothingStored, v.brickIds(), v.info().background};
      if (gradients) {
        const GradientBricks& g = v.gradientChannel();
        gradients_[s] = {g.storedBricks() ? g.pool() : kNothingStored, g.brickIds(), 0.0f};
        low_[s] = g.lowExponent();
      }
    }
    w_ = Traits::weight(access);
    const VolumeInfo& info = Traits::step(access, 0)->info();
    gx_ = info.brickGrid().x, gy_ = info.brickGrid().y;
  }

  // CellPoint::ofNonNegative of clamped positions (p >= 0: truncation is the floor).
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
  // clampToVoxelCentres, one axis.
  static HWY_INLINE VF clampAxis(VF p, float hi) { return hn::Min(hn::Max(p, hn::Zero(DF())), hn::Set(DF(), hi)); }
  HWY_INLINE void clamp(VF& px, VF& py, VF& pz) const {
    px = clampAxis(px, hi_.x), py = clampAxis(py, hi_.y), pz = clampAxis(pz, hi_.z);
  }

  // The pool offset of brick `id` (id < 0: not stored), bricks `stride` floats apart.
  static HWY_INLINE VI offsetOf(VI id, int stride) {
    const DI di;
    return hn::IfThenElse(id < hn::Zero(di), hn::Set(di, -1), hn::Mul(id, hn::Set(di, stride)));
  }
  HWY_INLINE VI cellOf(VI bx, VI by, VI bz) const {
    const DI di;
    return hn::Add(hn::Mul(hn::Add(hn::Mul(bz, hn::Set(di, gy_)), by), hn::Set(di, gx_)), bx);
  }
  // The brick ids of step s at brick cells (bx, by, bz) of the grid; of its gradient channel.
  HWY_INLINE VI idsAt(int s, VI bx, VI by, VI bz, uint32_t lanes = W::kAll) const {
    return W::gather(steps_[s].ids, cellOf(bx, by, bz), lanes);
  }
  HWY_INLINE VI gradientIdsAt(int s, VI bx, VI by, VI bz) const {
    return W::gather(gradients_[s].ids, cellOf(bx, by, bz));
  }

  // The value of a cell of the brick at `base` (offsets of the lanes' bricks,
  // per lane, -1: background) in step s: the sampler's reconstruction.
  HWY_INLINE VF cellValue(int s, const Offset* base, const Cells& c, uint32_t lanes = W::kAll) const {
    return valueIn(steps_[s], base, c, lanes);
  }

  // The world-space gradient from the steps' gradient channels (gradient_bricks.h)
  // at the lanes' cells, their gradient bricks at `base` (offsets per step,
  // -1: zero): the corners' words by the value's gathers, decoded (exactly),
  // then interpolated per axis by the sampler's reconstruction.
  // Only the lanes of `lanes` need to load (the others' words may read 0).
  HWY_INLINE void channelGradient(const Offset (*base)[N], const Cells& c, uint32_t lanes, VF& gx, VF& gy, VF& gz) const {
    VF x[kSteps], y[kSteps], z[kSteps];
    for (int s = 0; s < kSteps; ++s) {
      const Grid g{gradients_[s].pool, nullptr, 0.0f};
      if constexpr (Traits::kInterpolation == Interpolation::Nearest) {
        decode(valueIn(g, base[s], c), low_[s], x[s], y[s], z[s]);  // a zero word where nothing is stored
      } else {
        VF k[8], kx[8], ky[8], kz[8];
        corners(g, base[s], c, k, lanes);
        for (int i = 0; i < 8; ++i) decode(k[i], low_[s], kx[i], ky[i], kz[i]);
        const auto axis = [&](const VF* v) {
          return backgroundWhere(g, base[s], trilinear(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], c.fx, c.fy, c.fz));
        };
        x[s] = axis(kx), y[s] = axis(ky), z[s] = axis(kz);
      }
    }
    gx = blend(x), gy = blend(y), gz = blend(z);
  }
  // GradientBricks::decode of the words in `word`'s bits: m_a 2^(e + low).
  static HWY_INLINE void decode(VF word, int low, VF& x, VF& y, VF& z) {
    const DI di;
    const DF df;
    constexpr int kM = GradientBricks::kMantissaBits;
    const VI u = hn::BitCast(di, word);
    const VI e = hn::And(hn::ShiftRight<3 * kM>(u), hn::Set(di, GradientBricks::kTopExponent));
    const VF scale = hn::BitCast(df, hn::ShiftLeft<23>(hn::Add(e, hn::Set(di, low + 127))));
    // Each mantissa's 9 bits to the top, then back with the sign.
    x = hn::Mul(hn::ConvertTo(df, hn::ShiftRight<32 - kM>(hn::ShiftLeft<32 - 3 * kM>(u))), scale);
    y = hn::Mul(hn::ConvertTo(df, hn::ShiftRight<32 - kM>(hn::ShiftLeft<32 - 2 * kM>(u))), scale);
    z = hn::Mul(hn::ConvertTo(df, hn::ShiftRight<32 - kM>(hn::ShiftLeft<32 - kM>(u))), scale);
  }

  // The value and its slopes d/dx, d/dy, d/dz (index space) of the trilinear
  // cell: the analytic gradient of the reconstruction from the 8 voxels the
  // value reads (discontinuous at the cells' faces).
  HWY_INLINE VF valueAndSlopes(const Offset (*base)[N], const Cells& c, VF& sx, VF& sy, VF& sz) const {
    static_assert(Traits::kInterpolation == Interpolation::Trilinear, "slopes of the trilinear cell");
    VF v[kSteps], dx[kSteps], dy[kSteps], dz[kSteps];
    for (int s = 0; s < kSteps; ++s) {
      VF k[8];
      corners(steps_[s], base[s], c, k);
      const VF fx = c.fx, fy = c.fy, fz = c.fz;
      const auto lerp = [](VF a, VF b, VF t) { return hn::Add(a, hn::Mul(hn::Sub(b, a), t)); };
      const VF c00 = lerp(k[0], k[1], fx), c10 = lerp(k[2], k[3], fx), c01 = lerp(k[4], k[5], fx),
               c11 = lerp(k[6], k[7], fx);
      const VF c0 = lerp(c00, c10, fy), c1 = lerp(c01, c11, fy);
      v[s] = backgroundWhere(steps_[s], base[s], lerp(c0, c1, fz));
      dx[s] = lerp(lerp(hn::Sub(k[1], k[0]), hn::Sub(k[3], k[2]), fy), lerp(hn::Sub(k[5], k[4]), hn::Sub(k[7], k[6]), fy), fz);
      dy[s] = lerp(hn::Sub(c10, c00), hn::Sub(c11, c01), fz);
      dz[s] = hn::Sub(c1, c0);
      dx[s] = backgroundWhere({nullptr, nullptr, 0.0f}, base[s], dx[s]);
      dy[s] = backgroundWhere({nullptr, nullptr, 0.0f}, base[s], dy[s]);
      dz[s] = backgroundWhere({nullptr, nullptr, 0.0f}, base[s], dz[s]);
    }
    sx = blend(dx), sy = blend(dy), sz = blend(dz);
    return blend(v);
  }

  // The 8 corners of the lanes' trilinear cells in the bricks at `base`:
  // c000, c100, c010, c110, c001, c101, c011, c111.
  // Only the lanes of `lanes` need to load.
  static HWY_INLINE void corners(const Grid& sv, const Offset* base, const Cells& c, VF* k, uint32_t lanes = W::kAll) {
    const DI di;
    const VI seven = hn::Set(di, 7), nine = hn::Set(di, kPaddedSize);
    const VI x = hn::And(c.cx, seven), y = hn::And(c.cy, seven), z = hn::And(c.cz, seven);
    constexpr int sy = kPaddedSize, sz = kPaddedSize * kPaddedSize;
    const VI local = hn::Add(hn::Mul(hn::Add(hn::Mul(z, nine), y), nine), x);
    const float* p;
    const VI idx = indexIn(sv, base, local, p);
    W::gatherPair(p, idx, k[0], k[1], lanes);
    W::gatherPair(p + sy, idx, k[2], k[3], lanes);
    W::gatherPair(p + sz, idx, k[4], k[5], lanes);
    W::gatherPair(p + sz + sy, idx, k[6], k[7], lanes);
  }

  // A cell's reconstruction in the bricks at `base` of a grid (a step's
  // values or a gradient plane). Every lane reads inside the pool whatever it
  // is doing (offset 0 where its brick is the background), so no load waits
  // for a mask. `lanes`: the lanes whose value is wanted (the others may read nothing).
  HWY_INLINE VF valueIn(const Grid& sv, const Offset* base, const Cells& c, uint32_t lanes = W::kAll) const {
    const DI di;
    const DF df;
    const VI seven = hn::Set(di, 7), nine = hn::Set(di, kPaddedSize);
    VI x = hn::And(c.cx, seven), y = hn::And(c.cy, seven), z = hn::And(c.cz, seven);
    if constexpr (Traits::kInterpolation == Interpolation::Nearest) {
      // The nearest of the cell's 8 corners; the padding holds the + side.
      const VI one = hn::Set(di, 1);
      const VF halfV = hn::Set(df, 0.5f);
      x = hn::Add(x, hn::IfThenElseZero(hn::RebindMask(di, c.fx >= halfV), one));
      y = hn::Add(y, hn::IfThenElseZero(hn::RebindMask(di, c.fy >= halfV), one));
      z = hn::Add(z, hn::IfThenElseZero(hn::RebindMask(di, c.fz >= halfV), one));
      const VI local = hn::Add(hn::Mul(hn::Add(hn::Mul(z, nine), y), nine), x);
      const float* p;
      const VI idx = indexIn(sv, base, local, p);
      (void)lanes;
      return backgroundWhere(sv, base, W::gather(p, idx));
    } else {
      static_assert(Traits::kInterpolation == Interpolation::Trilinear, "a reconstruction the vector code has");
      (void)x, (void)y, (void)z, (void)nine;
      VF k[8];
      corners(sv, base, c, k, lanes);
      return backgroundWhere(sv, base, trilinear(k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], c.fx, c.fy, c.fz));
    }
  }

  // trilinearInBrick (volume_sampler.h), operation for operation: x, then y, then z.
  static HWY_INLINE VF trilinear(VF c000, VF c100, VF c010, VF c110, VF c001, VF c101, VF c011, VF c111, VF fx, VF fy,
                                 VF fz) {
    const VF c00 = hn::Add(c000, hn::Mul(hn::Sub(c100, c000), fx));
    const VF c10 = hn::Add(c010, hn::Mul(hn::Sub(c110, c010), fx));
    const VF c01 = hn::Add(c001, hn::Mul(hn::Sub(c101, c001), fx));
    const VF c11 = hn::Add(c011, hn::Mul(hn::Sub(c111, c011), fx));
    const VF c0 = hn::Add(c00, hn::Mul(hn::Sub(c10, c00), fy));
    const VF c1 = hn::Add(c01, hn::Mul(hn::Sub(c11, c01), fy));
    return hn::Add(c0, hn::Mul(hn::Sub(c1, c0), fz));
  }

  // A blend of the steps' values, as TwoSteps::anywhere blends them: (1 - w) a + w b.
  HWY_INLINE VF blend(const VF* v) const {
    if constexpr (kSteps == 1) {
      return v[0];
    } else {
      const DF df;
      return hn::Add(hn::Mul(v[0], hn::Set(df, 1 - w_)), hn::Mul(v[1], hn::Set(df, w_)));
    }
  }

  // The value at any point (clamped to the voxel centres first): the brick is
  // looked up per lane (Access::anywhere). `lanes`: the lanes whose value is
  // wanted; where gathers are masked only they load (the others' values are
  // then meaningless).
  HWY_INLINE VF anywhere(VF px, VF py, VF pz, uint32_t lanes = W::kAll) const {
    clamp(px, py, pz);
    const Cells c = cellsOf(px, py, pz);
    const VI bx = hn::ShiftRight<3>(c.cx), by = hn::ShiftRight<3>(c.cy), bz = hn::ShiftRight<3>(c.cz);
    VF v[kSteps];
    for (int s = 0; s < kSteps; ++s) {
      HWY_ALIGN Offset off[N];
      storeOffsets(offsetsOf(idsAt(s, bx, by, bz, lanes), kPaddedVoxels), off);
      v[s] = cellValue(s, off, c, lanes);
    }
    return blend(v);
  }

  // The world-space gradient by central differences of the reconstruction
  // (one index voxel each side, divided by the spacing), as milestone 1 took it.
  HWY_INLINE void centralDifferences(VF px, VF py, VF pz, Vec3f spacing, VF& gx, VF& gy, VF& gz) const {
    const DF df;
    const VF one = hn::Set(df, 1.0f);
    const auto diff = [&](VF ax, VF ay, VF az, VF bx, VF by, VF bz, float h) {
      return hn::Div(hn::Sub(anywhere(ax, ay, az), anywhere(bx, by, bz)), hn::Set(df, h));
    };
    gx = diff(hn::Add(px, one), py, pz, hn::Sub(px, one), py, pz, spacing.x);
    gy = diff(px, hn::Add(py, one), pz, px, hn::Sub(py, one), pz, spacing.y);
    gz = diff(px, py, hn::Add(pz, one), px, py, hn::Sub(pz, one), spacing.z);
  }

  // Pool offsets of brick ids (-1 where not stored), in the width's offset type.
  struct Offsets {
    VI narrow;        // N > 1
    int64_t wide[1];  // N == 1
  };
  static HWY_INLINE Offsets offsetsOf(VI id, int stride) {
    Offsets o{};
    if constexpr (N == 1) {
      const int32_t i = hn::GetLane(id);
      o.wide[0] = i < 0 ? -1 : int64_t(i) * stride;
    } else {
      o.narrow = offsetOf(id, stride);
    }
    return o;
  }
  static HWY_INLINE void storeOffsets(const Offsets& o, Offset* to) {
    if constexpr (N == 1) to[0] = o.wide[0];
    else hn::Store(o.narrow, DI(), to);
  }
  // `to` = o where the lanes of `m` are set, else kept.
  static HWY_INLINE void storeOffsetsWhere(uint32_t m, const Offsets& o, Offset* to) {
    if constexpr (N == 1) {
      if (m & 1) to[0] = o.wide[0];
    } else {
      const DI di;
      hn::Store(hn::IfThenElse(W::maskOf(di, m), o.narrow, hn::Load(di, to)), di, to);
    }
  }

  float background(int s) const { return steps_[s].background; }

 private:

  // Indices of `local` voxels in the lanes' bricks: from the pool's start
  // (32 bits, raycaster_simd.cpp checks the pool fits), or at width 1 from
  // the lane's brick itself. `p` receives the base pointer the indices are from.
  static HWY_INLINE VI indexIn(const Grid& sv, const Offset* base, VI local, const float*& p) {
    const DI di;
    if constexpr (N == 1) {
      p = sv.pool + (base[0] < 0 ? 0 : base[0]);
      return local;
    } else {
      p = sv.pool;
      const VI b = hn::Load(di, base);
      return hn::IfThenElseZero(b > hn::Set(di, -1), hn::Add(b, local));
    }
  }
  static HWY_INLINE VF backgroundWhere(const Grid& sv, const Offset* base, VF v) {
    const DF df;
    if constexpr (N == 1) {
      return base[0] < 0 ? hn::Set(df, sv.background) : v;
    } else {
      const DI di;
      return hn::IfThenElse(hn::RebindMask(df, hn::Load(di, base) < hn::Zero(di)), hn::Set(df, sv.background), v);
    }
  }

  Grid steps_[kSteps];
  Grid gradients_[kSteps] = {};
  int low_[kSteps] = {};  // the gradient channels' exponents (GradientBricks::lowExponent)
  float w_ = 0;
  Vec3f hi_;
  int32_t gx_ = 1, gy_ = 1;
};

// The light volume's transmittance towards the light at index-space points
// (LightVolume::visibility in vectors): the coarse grid's cell by the same
// clamps, its 8 corners gathered (clamped to the grid), then the same
// trilinear interpolation as a brick's cell.
template <class DF>
HWY_INLINE hn::Vec<DF> lightVisibility(const LightVolume& lv, hn::Vec<DF> px, hn::Vec<DF> py, hn::Vec<DF> pz) {
  using W = Lanes<DF>;
  using VF = typename W::VF;
  using VI = typename W::VI;
  const DF df;
  const typename W::DI di;
  const LightVolume::Grid g = lv.grid();
  const VF inv = hn::Set(df, 1.0f / float(g.factor));
  const auto axis = [&](VF p, int dim, VI& i0, VI& i1, VF& f) {
    const VF c = hn::Min(hn::Max(hn::Mul(p, inv), hn::Zero(df)), hn::Set(df, float(dim - 1)));
    i0 = hn::Min(hn::ConvertTo(di, c), hn::Set(di, std::max(dim - 2, 0)));
    f = hn::Sub(c, hn::ConvertTo(df, i0));
    i1 = hn::Min(hn::Add(i0, hn::Set(di, 1)), hn::Set(di, dim - 1));
  };
  VI x0, x1, y0, y1, z0, z1;
  VF fx, fy, fz;
  axis(px, g.dims.x, x0, x1, fx);
  axis(py, g.dims.y, y0, y1, fy);
  axis(pz, g.dims.z, z0, z1, fz);
  const VI sx = hn::Set(di, g.dims.x), sxy = hn::Set(di, g.dims.x * g.dims.y);
  const auto at = [&](VI x, VI y, VI z) { return W::gather(g.t, hn::Add(hn::Add(hn::Mul(z, sxy), hn::Mul(y, sx)), x)); };
  return VolumeFetch<DF, OneStep<TrilinearSampler>>::trilinear(at(x0, y0, z0), at(x1, y0, z0), at(x0, y1, z0), at(x1, y1, z0),
                                                               at(x0, y0, z1), at(x1, y0, z1), at(x0, y1, z1), at(x1, y1, z1),
                                                               fx, fy, fz);
}

}  // namespace HWY_NAMESPACE
}  // namespace farm
HWY_AFTER_NAMESPACE();

#endif  // FARM_RENDER_VOLUME_FETCH_INL_H_
