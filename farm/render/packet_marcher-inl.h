// The inner loop, written once over a SIMD width (docs/rendering.md, "The
// inner loop"): N rays at once, one per lane; N = 1 is the scalar reference,
// N = 4, 8, 16 the packets. Compiled once per instruction set: the
// raycaster_simd*.cpp files include it through hwy/foreach_target.h.
//
// Per lane, an iterator of pieces: the pieces of the global ray grid
// (ray_grid.h) inside the lane's runs (an interval [a, b] of the ray, the
// whole span or what clip planes keep, and a range of its segments, all of
// them or a visible span of the brick BVH), the owned bricks (a piece belongs
// to the renderer that owns the brick of its midpoint), and the jumps over
// transparent bricks (to the last piece before the brick's exit; the piece
// after it is re-examined inside the jump). The model (marcher_model-inl.h)
// classifies, shades and composites each piece.
//
// Events: a ray's surface hits (its renderer's cell of the ray, from Embree)
// are known before it marches; a lane whose next hit lies before its next
// piece's midpoint takes the hit in that step instead (composited by the same
// model, shaded by the same shade()), then goes on. Shadows are an input of
// shade(): the light volume read by the same trilinear interpolation.
//
// The loop is software-pipelined: each step samples its pieces, then
// classifies and composites what the step before took, so that the gathers
// of the one overlap the arithmetic of the other. A lane whose ray terminates
// drops the piece it has just sampled, uncounted; one past its run's last
// piece stays until that piece is composited. Each lane still adds its pieces
// and hits in order. A lane whose ray is done takes the next ray of the tile.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

#include "farm/render/camera.h"
#include "farm/render/march_frame.h"
#include "farm/render/packet_tables.h"
#include "farm/render/raycaster_simd.h"

#if defined(FARM_RENDER_PACKET_MARCHER_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef FARM_RENDER_PACKET_MARCHER_INL_H_
#undef FARM_RENDER_PACKET_MARCHER_INL_H_
#else
#define FARM_RENDER_PACKET_MARCHER_INL_H_
#endif

#include "farm/render/lanes-inl.h"
#include "farm/render/marcher_model-inl.h"
#include "farm/render/volume_fetch-inl.h"
#include "hwy/highway.h"

HWY_BEFORE_NAMESPACE();
namespace farm {
namespace HWY_NAMESPACE {

// A run of a ray: its interval [a, b] (the pieces of the segments ka..kb are
// cut to it) and the segments k0..k1 of it to march.
struct Run {
  float a, b;
  int32_t ka, kb, k0, k1;
};

// A lane's ray: index space o + t d (t world distance, the grid from tg0),
// 1 / d (0 where d is 0) and the world direction.
struct LaneRay {
  Vec3f o, d, inv, world;
  float tg0 = 0;
};

template <class DF, class Access, class Model>
class PacketMarcher {
 public:
  using W = Lanes<DF>;
  using Fetch = VolumeFetch<DF, Access>;
  using ModelLanes = std::conditional_t<Model::kMaps, MapsLanes<DF, Model>, ColourLanes<DF, Model>>;
  using Offset = typename Fetch::Offset;
  static constexpr size_t N = W::N;
  static constexpr int kSteps = Fetch::kSteps;
  static constexpr bool kHits = Model::kHits;
  static constexpr uint32_t kAll = W::kAll;

  PacketMarcher(const march::Frame<Access, Model>& f, const simd::PacketTables& tables)
      : f_(f), tables_(tables), fetch_(f.vol, f.s.centresHi, kChannel && gradient() == Gradient::Precomputed),
        model_(f.model, tables) {
    const VolumeInfo& info = f.vol.info();
    dims_ = info.dims;
    // Idle lanes still compute (their results are masked off): their state
    // must address inside the pool and the tables.
    for (size_t l = 0; l < N; ++l) {
      L_.bx[l] = L_.by[l] = L_.bz[l] = -1;
      for (int s = 0; s < kSteps; ++s) L_.base[s][l] = L_.gbase[s][l] = -1;
      L_.hitT[l] = kNoHit;
      model_.reset(l);
    }
  }

  uint32_t active() const { return active_; }
  uint32_t terminated() const { return terminated_; }

  // Lane l takes a ray: its geometry and accumulators, its surface hits
  // (sorted by t; with kHits), no run yet.
  void takeRay(size_t l, const LaneRay& r, const typename Model::Ray& acc, const SurfaceHit* hits, uint32_t hitCount) {
    L_.ox[l] = r.o.x, L_.oy[l] = r.o.y, L_.oz[l] = r.o.z;
    L_.dx[l] = r.d.x, L_.dy[l] = r.d.y, L_.dz[l] = r.d.z;
    L_.ix[l] = r.inv.x, L_.iy[l] = r.inv.y, L_.iz[l] = r.inv.z;
    L_.wx[l] = r.world.x, L_.wy[l] = r.world.y, L_.wz[l] = r.world.z;
    L_.t0[l] = r.tg0;
    model_.load(l, acc);
    terminated_ &= ~(1u << l);
    if constexpr (kHits) {
      hits_[l] = hits, hitCount_[l] = hitCount, hitNext_[l] = 0;
      L_.hitT[l] = hitCount ? hits[0].t : kNoHit;
    }
    (void)hits, (void)hitCount;
  }
  // Starts lane l on a run of its ray: Marcher::marchRange's start, a fresh
  // brick cursor.
  void startRun(size_t l, const Run& run) {
    const uint32_t bit = 1u << l;
    L_.a[l] = run.a, L_.b[l] = run.b;
    L_.k[l] = run.k0, L_.kEnd[l] = run.k1, L_.ka[l] = run.ka, L_.kb[l] = run.kb;
    L_.bx[l] = L_.by[l] = L_.bz[l] = -1;
    for (int s = 0; s < kSteps; ++s) L_.base[s][l] = L_.gbase[s][l] = -1;
    transparent_ |= bit;
    L_.lastEnd[l] = -std::numeric_limits<float>::infinity();
    L_.lastValue[l] = 0;
    hitsOnly_ &= ~bit;
    active_ |= bit;
  }
  // Lane l's ray has no pieces left but hits: it takes them one per step.
  bool hasHitsLeft(size_t l) const { return kHits && L_.hitT[l] != kNoHit; }
  void startHitsOnly(size_t l) {
    hitsOnly_ |= 1u << l;
    active_ |= 1u << l;
  }
  void storeRay(size_t l, typename Model::Ray& r) const { model_.store(l, r); }

  // Marches the active lanes until fewer than `minActive` are left (1: until
  // every lane is done). A lane leaves when its run is done or its ray has
  // terminated (then its bit is in terminated()).
  void march(size_t minActive, MarchCounters& st) {
    StepCounters n;
    minActive = std::max<size_t>(minActive, 1);
    typename ModelLanes::Regs R = model_.loadRegs();  // lanes change rays only between calls
    while (size_t(hwy::PopCount(active_)) >= minActive) {
      if (active_ == kAll && !draining_ && !hitsOnly_) {
        // Every lane busy: the data path does not depend on which lanes are.
        // Stops when a lane is done or draining.
        while (step<true>(n, R)) {
        }
      } else {
        step<false>(n, R);
      }
    }
    model_.storeRegs(R);
    st.samples += n.samples;
    st.bricksSkipped += n.skipped;
    st.bricksVisited += n.visited;
    st.gradients += n.gradients;
    st.raysTerminatedEarly += n.early;
    st.shadowSamples += n.shadows;
    st.laneSteps += n.steps;
    if constexpr (Access::kBlend) st.blendedSamples += n.samples;
  }

 private:
  using VF = typename W::VF;
  using VI = typename W::VI;
  using DI = typename W::DI;
  using MF = typename W::MF;
  using Pending = PendingPieces<N>;
  static constexpr float kNoHit = std::numeric_limits<float>::infinity();
  // Shaded frames take the gradient as the model says (march::ColorModel::gradient):
  // central differences of the reconstruction, the same from the gradient
  // channel, or the trilinear cell's own slopes (trilinear sampling only).
  static constexpr bool kChannel = Model::kShaded;
  static constexpr bool kSlopes = Model::kShaded && Fetch::Traits::kInterpolation == Interpolation::Trilinear;
  Gradient gradient() const {
    if constexpr (Model::kShaded) return f_.model.gradient;
    return Gradient::CentralDifferences;
  }

  struct LaneState {
    HWY_ALIGN float ox[N], oy[N], oz[N], dx[N], dy[N], dz[N];
    HWY_ALIGN float ix[N], iy[N], iz[N];  // 1 / d
    HWY_ALIGN float wx[N], wy[N], wz[N];  // world direction (shading)
    HWY_ALIGN float t0[N], a[N], b[N];    // grid origin, the run's interval
    HWY_ALIGN int32_t k[N], kEnd[N], ka[N], kb[N];
    HWY_ALIGN int32_t bx[N], by[N], bz[N];      // the cursor's brick
    HWY_ALIGN Offset base[kSteps][N];           // its pool offsets (-1: background)
    HWY_ALIGN Offset gbase[kSteps][N];          // its gradient channel's (-1: zero; precomputed gradients only)
    HWY_ALIGN float lastEnd[N], lastValue[N];   // pre-integration: the last piece's back end
    HWY_ALIGN float hitT[N];                    // the next surface hit's t (kNoHit: none)
  };
  // Per-iteration scratch: the pieces cut by an interval's end.
  struct Ends {
    HWY_ALIGN float start[N], length[N];
  };
  struct Entered {
    uint32_t visited, skipped;
  };
  // The pieces' gradient bricks (precomputed gradients), read when the model shades them.
  struct PendingBricks {
    HWY_ALIGN Offset gbase[kSteps][N];
  };

  // One piece (or hit) for every active lane (kFull: every lane is, none is
  // draining or taking only hits): samples it, then classifies and
  // composites what the last step took. False when a lane is done or draining.
  template <bool kFull>
  HWY_INLINE bool step(StepCounters& n, typename ModelLanes::Regs& R) {
    const DF df;
    const DI di;
    const float dt = f_.s.dt;
    const VF dtV = hn::Set(df, dt), halfV = hn::Set(df, 0.5f);
    // Sampling does not wait for the last pieces' compositing: a lane that
    // terminates there has its piece of this step dropped below (and the
    // brick it entered uncounted), as if it had never been sampled.
    const uint32_t active = kFull ? kAll : active_ & ~draining_;
    const uint32_t marching = kFull ? kAll : active & ~hitsOnly_;
    Pending& P = P_[pp_];
    const VI k = hn::Load(di, L_.k);
    const VF t0 = hn::Load(df, L_.t0);
    // The piece: a whole segment, or (at the interval's ends) cut by a or b.
    VF start = hn::Add(t0, hn::Mul(hn::ConvertTo(df, k), dtV));
    VF length = dtV;
    uint32_t ends = marching & W::bitsOf(di, hn::Or(k == hn::Load(di, L_.ka), k == hn::Load(di, L_.kb)));
    // Of those, the pieces shorter than a segment: a whole one classifies as
    // any other (the scalar classification leaves a fraction of 1 alone).
    uint32_t cut = 0;
    if (ends) {
      for (uint32_t e = ends; e; e &= e - 1) {
        const size_t l = W::lowestLane(e);
        const RayPiece pc = RayGrid(L_.t0[l], dt).piece(L_.k[l], L_.a[l], L_.b[l]);
        E_.start[l] = pc.start, E_.length[l] = pc.length, P.fraction[l] = pc.fraction;
        if (pc.fraction != 1.0) cut |= 1u << l;
      }
      const MF em = W::maskOf(df, ends);
      start = hn::IfThenElse(em, hn::Load(df, E_.start), start);
      length = hn::IfThenElse(em, hn::Load(df, E_.length), length);
    }
    const VF mid = hn::Add(start, hn::Mul(halfV, length));
    // Events: a hit before the piece's midpoint goes first (the piece waits).
    uint32_t hitNow = 0;
    if constexpr (kHits) {
      const VF tHit = hn::Load(df, L_.hitT);
      hitNow = active & (W::bitsOf(df, tHit < mid) | (hitsOnly_ & W::bitsOf(df, tHit < hn::Set(df, kNoHit))));
      ends &= ~hitNow, cut &= ~hitNow;
    }
    const uint32_t walking = marching & ~hitNow;
    const uint32_t pieces = walking & W::bitsOf(df, length > hn::Zero(df));
    n.steps += W::count(pieces);

    // The midpoint's cell and brick.
    const VF ox = hn::Load(df, L_.ox), oy = hn::Load(df, L_.oy), oz = hn::Load(df, L_.oz);
    const VF dx = hn::Load(df, L_.dx), dy = hn::Load(df, L_.dy), dz = hn::Load(df, L_.dz);
    VF px, py, pz;
    clampedAt(ox, oy, oz, dx, dy, dz, mid, px, py, pz);
    const typename Fetch::Cells c = Fetch::cellsOf(px, py, pz);
    const VI bx = hn::ShiftRight<3>(c.cx), by = hn::ShiftRight<3>(c.cy), bz = hn::ShiftRight<3>(c.cz);
    const auto same = hn::And(hn::And(bx == hn::Load(di, L_.bx), by == hn::Load(di, L_.by)), bz == hn::Load(di, L_.bz));
    const uint32_t changed = pieces & ~W::bitsOf(di, same);
    Entered entered{};
    const uint32_t passed = changed ? enterBricks(changed, bx, by, bz, entered) : 0;
    const uint32_t sample = pieces & ~passed & ~transparent_;

    if (sample) {
      VF x, cellValue;
      bool sloped = false;
      if constexpr (kSlopes) {
        if (gradient() == Gradient::Trilinear) {
          // The value and the cell's slopes from the same 8 voxels, the slopes
          // in world units (pre-integrated pieces shade from them too).
          VF sx, sy, sz;
          cellValue = fetch_.valueAndSlopes(L_.base, c, sx, sy, sz);
          const Vec3f sp = f_.s.spacing;
          hn::Store(hn::Div(sx, hn::Set(df, sp.x)), df, P.gx), hn::Store(hn::Div(sy, hn::Set(df, sp.y)), df, P.gy);
          hn::Store(hn::Div(sz, hn::Set(df, sp.z)), df, P.gz);
          sloped = true;
        }
      }
      if constexpr (Model::kPreIntegrated) {
        const MF sm = W::maskOf(df, sample);
        const VF end = hn::Add(start, length);
        // The back end: from the cursor's brick when every lane's end cell is
        // in it (the same voxels, so the same bits), without looking its brick
        // up per lane (a gather the value's gathers wait for).
        VF ex, ey, ez;
        clampedAt(ox, oy, oz, dx, dy, dz, end, ex, ey, ez);
        const typename Fetch::Cells ce = Fetch::cellsOf(ex, ey, ez);
        const auto inBrick = hn::And(hn::And(hn::ShiftRight<3>(ce.cx) == bx, hn::ShiftRight<3>(ce.cy) == by),
                                     hn::ShiftRight<3>(ce.cz) == bz);
        VF xb;
        if (sample & ~W::bitsOf(di, inBrick)) {
          xb = normalise(fetch_.anywhere(ex, ey, ez, sample));
        } else {
          VF v[kSteps];
          for (int s = 0; s < kSteps; ++s) v[s] = fetch_.cellValue(s, L_.base[s], ce, sample);
          xb = normalise(fetch_.blend(v));
        }
        const VF lastEnd = hn::Load(df, L_.lastEnd), lastValue = hn::Load(df, L_.lastValue);
        // The front end: the last piece's back end where the pieces touch;
        // only the lanes where they do not read the volume (after a jump, a
        // new run or ray: a few lanes of a packet at a time).
        const MF reuse = start == lastEnd;
        VF xf = lastValue;
        const uint32_t fresh = sample & ~W::bitsOf(df, reuse);
        if (fresh) xf = hn::IfThenElse(reuse, lastValue, valueAt(ox, oy, oz, dx, dy, dz, start, fresh));
        x = hn::Mul(halfV, hn::Add(xf, xb));
        hn::Store(hn::IfThenElse(sm, end, lastEnd), df, L_.lastEnd);
        hn::Store(hn::IfThenElse(sm, xb, lastValue), df, L_.lastValue);
        hn::Store(xf, df, P.xf), hn::Store(xb, df, P.xb);
      } else if (sloped) {
        x = normalise(cellValue);
      } else {
        VF v[kSteps];
        for (int s = 0; s < kSteps; ++s) v[s] = fetch_.cellValue(s, L_.base[s], c);
        x = normalise(fetch_.blend(v));
      }
      // The channel is read when the model shades, for the lanes it shades
      // only (the gathers masked: a transparent sample loads no gradient
      // word); the pieces keep their gradient bricks till then.
      if (kChannel && gradient() == Gradient::Precomputed) std::memcpy(G_[pp_].gbase, L_.gbase, sizeof L_.gbase);
      hn::Store(x, df, P.x);
      if constexpr (Model::TapType::kOn) hn::Store(k, di, P.k);
      if constexpr (Model::kShaded) hn::Store(px, df, P.px), hn::Store(py, df, P.py), hn::Store(pz, df, P.pz);
      if constexpr (Model::kMaps && Model::kWithLayers) hn::Store(start, df, P.start), hn::Store(length, df, P.length);
    }
    if constexpr (kHits) {
      if (hitNow) takeHits(hitNow, H_[pp_]);
    }

    // What the last step took, classified and composited while this step's gathers are on their way.
    uint32_t done = 0;
    if (pending_) done |= addPending(P_[pp_ ^ 1], G_[pp_ ^ 1], n, R);
    if constexpr (kHits) {
      if (pendingHits_) done |= addPendingHits(H_[pp_ ^ 1], n, R);
    }
    if (done) {
      terminated_ |= done;
      n.early += W::count(done);
    }
    const uint32_t kept = sample & ~done;
    n.visited += W::count(entered.visited & ~done);
    n.skipped += W::count(entered.skipped & ~done);
    pending_ = kept;
    pendingEnds_ = cut & kept;
    pendingHits_ = hitNow & ~done;
    pp_ ^= 1;

    // Next piece for the lanes that walked; a lane past its last one leaves
    // once what it took is composited, as does one whose hits are all taken.
    // From L_.k, not k: enterBricks has moved the lanes that jump.
    const VI next = hn::Add(hn::Load(di, L_.k), hn::IfThenElseZero(W::maskOf(di, walking), hn::Set(di, 1)));
    hn::Store(next, di, L_.k);
    uint32_t past = walking & ~done & ~W::bitsOf(di, hn::Add(hn::Load(di, L_.kEnd), hn::Set(di, 1)) > next);
    if constexpr (kHits) {
      if (hitsOnly_) past |= hitsOnly_ & active & ~done & W::bitsOf(df, hn::Load(df, L_.hitT) == hn::Set(df, kNoHit));
    }
    const uint32_t inFlight = kept | pendingHits_;
    const uint32_t left = done | draining_ | (past & ~inFlight);
    active_ &= ~left;
    draining_ = past & inFlight;
    return (left | draining_) == 0;
  }

  // The lanes of `hits` take their next surface hit: its data into H, the
  // lane's next hit up.
  void takeHits(uint32_t hits, PendingHits<N>& H) {
    for (uint32_t b = hits; b; b &= b - 1) {
      const size_t l = W::lowestLane(b);
      const SurfaceHit& h = hits_[l][hitNext_[l]++];
      H.nx[l] = h.normal.x, H.ny[l] = h.normal.y, H.nz[l] = h.normal.z;
      H.r[l] = h.color.r, H.g[l] = h.color.g, H.b[l] = h.color.b;
      H.opacity[l] = double(h.opacity);
      // Where it lies in index space (its shadow): o + d t.
      H.px[l] = L_.ox[l] + L_.dx[l] * h.t, H.py[l] = L_.oy[l] + L_.dy[l] * h.t, H.pz[l] = L_.oz[l] + L_.dz[l] * h.t;
      L_.hitT[l] = hitNext_[l] < hitCount_[l] ? hits_[l][hitNext_[l]].t : kNoHit;
    }
  }

  // Inlined into step(): out of line, its call and the spills around it were
  // 8 % of the unshaded tile's instructions (callgrind, AVX2).
  HWY_INLINE uint32_t addPending(const Pending& P, const PendingBricks& G, StepCounters& n,
                                 typename ModelLanes::Regs& R) {
    const DF df;
    n.samples += W::count(pending_);
    // Inlined too: with the channel's gathers in it GCC kept it out of line
    // (61 copies in farm-render, ~18 % of the shaded orbit's samples in them).
    const auto gradientAt = [&](uint32_t lit, VF& gx, VF& gy, VF& gz) __attribute__((always_inline)) {
      (void)lit, (void)G;
      if (kChannel && gradient() == Gradient::Precomputed) {
        fetch_.channelGradient(G.gbase, Fetch::cellsOf(hn::Load(df, P.px), hn::Load(df, P.py), hn::Load(df, P.pz)), lit,
                               gx, gy, gz);
      } else if (kSlopes && gradient() == Gradient::Trilinear) {
        gx = hn::Load(df, P.gx), gy = hn::Load(df, P.gy), gz = hn::Load(df, P.gz);  // taken with the value
      } else {
        const VF px = hn::Load(df, P.px), py = hn::Load(df, P.py), pz = hn::Load(df, P.pz);
        fetch_.centralDifferences(px, py, pz, f_.s.spacing, gx, gy, gz);
      }
    };
    return model_.addPieces(P, pending_, pendingEnds_, hn::Load(df, L_.wx), hn::Load(df, L_.wy), hn::Load(df, L_.wz),
                            gradientAt, n, R);
  }
  uint32_t addPendingHits(const PendingHits<N>& H, StepCounters& n, typename ModelLanes::Regs& R) {
    const DF df;
    if constexpr (kHits) {
      return model_.addHits(H, pendingHits_, hn::Load(df, L_.wx), hn::Load(df, L_.wy), hn::Load(df, L_.wz), n, R);
    }
    (void)H, (void)n, (void)R;
    return 0;
  }

  // The brick entry of the `changed` lanes, whose piece lies in brick (bx,
  // by, bz), not the cursor's: another renderer's brick passes the piece over
  // (the cursor stays); a transparent one passes it and jumps k to the last
  // piece before the brick's exit. Returns the lanes whose piece is passed
  // over; `entered` says which lanes entered a brick to march (visited) or to skip.
  uint32_t enterBricks(uint32_t changed, VI bx, VI by, VI bz, Entered& out) {
    const DF df;
    const DI di;
    const Bounds3i& own = f_.s.owned;
    const auto inside = [&](VI b, int lo, int hi) { return hn::And(b > hn::Set(di, lo - 1), hn::Set(di, hi) > b); };
    const uint32_t entered =
        changed & W::bitsOf(di, hn::And(hn::And(inside(bx, own.lo.x, own.hi.x), inside(by, own.lo.y, own.hi.y)),
                                        inside(bz, own.lo.z, own.hi.z)));
    uint32_t passed = changed & ~entered;  // another renderer's bricks
    if (!entered) return passed;
    const hn::Mask<DI> em = W::maskOf(di, entered);
    const Vec3i n = own.hi - own.lo;
    const VI cell = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::Sub(bz, hn::Set(di, own.lo.z)), hn::Set(di, n.y)),
                                            hn::Sub(by, hn::Set(di, own.lo.y))),
                                    hn::Set(di, n.x)),
                            hn::Sub(bx, hn::Set(di, own.lo.x)));
    const VI state = W::gather(tables_.bricks.data(), hn::IfThenElseZero(em, cell));
    hn::Store(hn::IfThenElse(em, bx, hn::Load(di, L_.bx)), di, L_.bx);
    hn::Store(hn::IfThenElse(em, by, hn::Load(di, L_.by)), di, L_.by);
    hn::Store(hn::IfThenElse(em, bz, hn::Load(di, L_.bz)), di, L_.bz);
    const uint32_t clear = entered & W::bitsOf(di, state > hn::Set(di, simd::PacketTables::kTransparent));
    const uint32_t opaque = entered & ~clear;
    transparent_ = (transparent_ & ~entered) | opaque;
    out.visited = clear, out.skipped = opaque;
    passed |= opaque;
    if (clear) {
      Fetch::storeOffsetsWhere(clear, Fetch::offsetsOf(state, kPaddedVoxels), L_.base[0]);
      if constexpr (kSteps == 2) {
        // The second step's brick: its own id at the same place.
        Fetch::storeOffsetsWhere(clear, Fetch::offsetsOf(fetch_.idsAt(1, bx, by, bz), kPaddedVoxels), L_.base[1]);
      }
      if (kChannel && gradient() == Gradient::Precomputed)
        for (int s = 0; s < kSteps; ++s)
          Fetch::storeOffsetsWhere(clear, Fetch::offsetsOf(fetch_.gradientIdsAt(s, bx, by, bz), GradientBricks::kBrickFloats),
                                   L_.gbase[s]);
    }
    if (opaque) {
      // The rays from the lanes' state (passing them as arguments costs the
      // caller spills of its registers on every brick entry).
      const VF ox = hn::Load(df, L_.ox), oy = hn::Load(df, L_.oy), oz = hn::Load(df, L_.oz);
      const VF dx = hn::Load(df, L_.dx), dy = hn::Load(df, L_.dy), dz = hn::Load(df, L_.dz);
      const VF t0 = hn::Load(df, L_.t0);
      // Transparent: the slab test against the brick's sample region (VolumeInfo::sampleRegion), then the jump.
      const auto axis = [&](VI b, int dim, VF o, VF d, VF inv, VF& tin, VF& tout, MF& miss) {
        const VI lo8 = hn::ShiftLeft<3>(b), hi8 = hn::ShiftLeft<3>(hn::Add(b, hn::Set(di, 1)));
        const VF lo = hn::IfThenElse(hn::RebindMask(df, b > hn::Zero(di)), hn::ConvertTo(df, lo8), hn::Set(df, -0.5f));
        const VF hi = hn::IfThenElse(hn::RebindMask(df, hi8 > hn::Set(di, dim - 1)), hn::Set(df, float(dim) - 0.5f),
                                     hn::ConvertTo(df, hi8));
        clipAxis<DF>(o, d, inv, lo, hi, tin, tout, miss);
      };
      VF tin = hn::Zero(df), tout = hn::Set(df, std::numeric_limits<float>::max());
      MF miss = hn::Lt(tin, tin);  // none
      axis(bx, dims_.x, ox, dx, hn::Load(df, L_.ix), tin, tout, miss);
      axis(by, dims_.y, oy, dy, hn::Load(df, L_.iy), tin, tout, miss);
      axis(bz, dims_.z, oz, dz, hn::Load(df, L_.iz), tin, tout, miss);
      const uint32_t jump = opaque & ~W::bitsOf(df, miss) & W::bitsOf(df, tin <= tout);
      if (jump) {
        const VF fl = hn::Floor(hn::Sub(hn::Div(hn::Sub(tout, t0), hn::Set(df, f_.s.dt)), hn::Set(df, 0.5f)));
        const VI target = hn::Sub(hn::ConvertTo(di, fl), hn::Set(di, 1));
        const VI k = hn::Load(di, L_.k);
        const VI to = hn::Max(k, target);
        // The piece after the jump, computed as step() computes a midpoint:
        // passed here when it is a whole one still in this brick, so that no
        // step is spent on it (8 % of a frame's lane steps in bench_renderer).
        const VI nk = hn::Add(to, hn::Set(di, 1));
        const VF dtV = hn::Set(df, f_.s.dt);
        const VF mid = hn::Add(hn::Add(t0, hn::Mul(hn::ConvertTo(df, nk), dtV)), hn::Mul(hn::Set(df, 0.5f), dtV));
        VF px, py, pz;
        clampedAt(ox, oy, oz, dx, dy, dz, mid, px, py, pz);
        const typename Fetch::Cells c = Fetch::cellsOf(px, py, pz);
        const auto here =
            hn::And(hn::And(hn::ShiftRight<3>(c.cx) == bx, hn::ShiftRight<3>(c.cy) == by), hn::ShiftRight<3>(c.cz) == bz);
        const auto whole =
            hn::And(hn::And(nk != hn::Load(di, L_.ka), nk != hn::Load(di, L_.kb)), hn::Load(di, L_.kEnd) > to);
        hn::Store(hn::IfThenElse(W::maskOf(di, jump), hn::IfThenElse(hn::And(here, whole), nk, to), k), di, L_.k);
      }
    }
    return passed;
  }

  HWY_INLINE VF normalise(VF v) const {
    const DF df;
    return hn::Mul(hn::Sub(v, hn::Set(df, f_.s.norm.lo)), hn::Set(df, f_.s.norm.invSpan));
  }
  // The normalised value at ray distance t (clamped into the voxel centres).
  HWY_INLINE VF valueAt(VF ox, VF oy, VF oz, VF dx, VF dy, VF dz, VF t, uint32_t lanes = kAll) const {
    VF px, py, pz;
    clampedAt(ox, oy, oz, dx, dy, dz, t, px, py, pz);
    return normalise(fetch_.anywhere(px, py, pz, lanes));
  }
  // clampToVoxelCentres(o + d t): where a piece of the ray samples.
  HWY_INLINE void clampedAt(VF ox, VF oy, VF oz, VF dx, VF dy, VF dz, VF t, VF& px, VF& py, VF& pz) const {
    px = hn::Add(ox, hn::Mul(dx, t)), py = hn::Add(oy, hn::Mul(dy, t)), pz = hn::Add(oz, hn::Mul(dz, t));
    fetch_.clamp(px, py, pz);
  }

  const march::Frame<Access, Model>& f_;
  const simd::PacketTables& tables_;
  Fetch fetch_;
  ModelLanes model_;
  Vec3i dims_;
  LaneState L_{};
  Ends E_{};
  Pending P_[2]{};  // this step's pieces and the last step's, by turns
  PendingBricks G_[2]{};
  struct NoHits {};
  std::conditional_t<kHits, PendingHits<N>[2], NoHits[2]> H_{};
  int pp_ = 0;
  // The lanes' surface hits (kHits): each lane's sorted list, how many, the next.
  const SurfaceHit* hits_[N] = {};
  uint32_t hitCount_[N] = {}, hitNext_[N] = {};
  uint32_t active_ = 0, transparent_ = 0, terminated_ = 0;
  // Lanes whose last step sampled a piece still to classify (those cut short
  // by an interval's end: pendingEnds_) or took a hit still to composite;
  // lanes past their run's last piece that stay active until it is; lanes
  // that only take hits (no piece left).
  uint32_t pending_ = 0, pendingEnds_ = 0, pendingHits_ = 0, draining_ = 0, hitsOnly_ = 0;
};

// --- a tile ---------------------------------------------------------------------

// The rays of a tile's pixels, N at a time: Camera::ray, the index-space
// direction and the two slab tests of a ray (the whole domain, then this
// renderer's region), operation for operation as the scalar functions, so
// bit for bit (these files have no FMA).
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
    // The slab test of one box.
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
      for (int a = 0; a < 3; ++a)
        w[a] = hn::Add(hn::Add(hn::Set(df, f[a]), hn::Mul(hn::Set(df, r[a]), su)), hn::Mul(hn::Set(df, u[a]), sv));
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

// A ray's runs (Run): per kept span of the clip region (or the whole span),
// the segments whose midpoints may lie in the renderer's part [ta, tb] of it,
// and with the brick BVH only those in its visible spans: Marcher::marchInterval's ranges.
template <class Access, class Model>
void runsOf(const march::Frame<Access, Model>& f, const LaneRay& r, float tg1, float ta, float tb,
            const std::vector<RaySpan>& spans, std::vector<Run>& runs) {
  runs.clear();
  const RayGrid grid(r.tg0, f.s.dt);
  thread_local std::vector<std::pair<float, float>> visible;
  for (const RaySpan& sp : spans) {
    if (!(sp.t1 > ta && sp.t0 < tb)) continue;
    const float a = sp.t0, b = sp.t1, sa = std::max(ta, a), sb = std::min(tb, b);
    const int64_t ka = grid.firstSegment(a), kb = grid.lastSegment(a, b);
    const int64_t k0 = std::max(ka, grid.firstFrom(sa)), k1 = std::min(kb, grid.lastUpTo(sb));
    if (k0 > k1) continue;
    if (f.intervals == nullptr) {
      runs.push_back({a, b, int32_t(ka), int32_t(kb), int32_t(k0), int32_t(k1)});
      continue;
    }
    f.intervals->intersect(r.o, r.d, sa, sb, visible);
    int64_t kNext = k0;
    for (const auto& [s0, s1] : visible) {
      const int64_t from = std::max(kNext, grid.firstFrom(s0)), to = std::min(k1, grid.lastUpTo(s1));
      if (from > to) continue;
      runs.push_back({a, b, int32_t(ka), int32_t(kb), int32_t(from), int32_t(to)});
      kNext = to + 1;
    }
  }
  (void)tg1;
}

// The rays of `tile` (pixels x0..x1, y0..y1), in packets of 4 x (N / 4)
// pixels (one at a time at width 1); a lane whose ray is done takes the next
// ray of the tile, so the lanes stay busy. `rays` (row-major over the tile,
// initialised by the caller) receives each ray's accumulators. For every
// pixel: the ray's runs one after the other (several with clipping or the
// brick BVH) and its surface hits between them, accumulators carried along,
// until the ray terminates.
template <class DF, class Access, class Model>
void marchTileWith(const march::Frame<Access, Model>& f, const simd::PacketTables& tables, const Camera& cam,
                   Vec3f voxelZero, const Rect2i& tile, typename Model::Ray* rays, MarchCounters& st) {
  using Packet = PacketMarcher<DF, Access, Model>;
  constexpr size_t N = Packet::N;
  constexpr int bw = N >= 4 ? 4 : int(N), bh = int(N) / bw;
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
  const Vec3f spacing = f.vol.info().spacing;
  const Vec3f origin = (cam.eye() - voxelZero) / spacing;  // every ray's, in index space
  tileRays.compute(cam, origin, spacing, f.s.domain, f.s.ownedRegion, orderX, orderY);
  // The tile's surface hits before it marches, in Embree packets of
  // neighbouring rays (bench_scene_effects: 0.57-0.75x the time of one query
  // per ray, the same hits): each ray's query is this renderer's cell of the
  // ray, its bricks extended to infinity at the domain's faces, so that
  // geometry beyond the volume has one owner.
  thread_local std::vector<std::vector<SurfaceHit>> tileHits;
  if constexpr (Model::kHits) {
    constexpr int K = SurfaceScene::kPacket;
    if (tileHits.size() < pixels) tileHits.resize(pixels);
    Ray query[K];
    float q0[K], q1[K];
    for (size_t i0 = 0; i0 < pixels; i0 += K) {
      const int n = int(std::min<size_t>(K, pixels - i0));
      for (int q = 0; q < n; ++q) {
        const size_t i = i0 + size_t(q);
        const Vec3f d{tileRays.d[0][i], tileRays.d[1][i], tileRays.d[2][i]};
        query[q] = Ray{cam.eye(), {tileRays.world[0][i], tileRays.world[1][i], tileRays.world[2][i]}};
        if (!march::clipRay(origin, d, f.fx.surfaceCell.lo, f.fx.surfaceCell.hi, q0[q], q1[q])) q0[q] = q1[q] = 0;
      }
      f.fx.surfaces->intersectPacket(query, q0, q1, n, &tileHits[i0], st);
    }
  }

  // A lane's ray: its pixel (-1: none), its runs and its hits.
  struct Lane {
    int pixel = -1;
    size_t run = 0;
  };
  thread_local std::vector<Run> laneRuns[N];
  thread_local std::vector<RaySpan> spans;
  Lane lane[N];
  const ClipRegion* clip = f.fx.clip;
  const bool packets = N > 1;
  // Starts lane l on the next run of its ray, or on its last hits; false when nothing is left.
  const auto nextRun = [&](Packet& packet, size_t l) {
    Lane& r = lane[l];
    if (r.run < laneRuns[l].size()) {
      packet.startRun(l, laneRuns[l][r.run++]);
      return true;
    }
    if (packet.hasHitsLeft(l)) {
      packet.startHitsOnly(l);
      return true;
    }
    return false;
  };

  Packet packet(f, tables);
  size_t next = 0;
  constexpr uint32_t kAll = Packet::kAll;
  for (;;) {
    for (uint32_t idle = ~packet.active() & kAll; idle; idle &= idle - 1) {
      const size_t l = size_t(hwy::Num0BitsBelowLS1Bit_Nonzero32(idle));
      Lane& r = lane[l];
      if (r.pixel >= 0) {
        // Its run is done: the next one, unless the ray has terminated.
        if (!(packet.terminated() & (1u << l)) && nextRun(packet, l)) continue;
        packet.storeRay(l, rays[r.pixel]);
        r.pixel = -1;
      }
      while (next < pixels) {
        const size_t i = next++;
        const TileRays<DF>& tr = tileRays;
        const bool volume = tr.hit[i];
        if (!volume && !Model::kHits) continue;
        const int pixel = (orderY[i] - tile.y0) * w + (orderX[i] - tile.x0);  // row-major in the tile
        LaneRay ray;
        ray.o = origin, ray.d = {tr.d[0][i], tr.d[1][i], tr.d[2][i]}, ray.inv = {tr.inv[0][i], tr.inv[1][i], tr.inv[2][i]};
        ray.world = {tr.world[0][i], tr.world[1][i], tr.world[2][i]};
        ray.tg0 = tr.tg0[i];
        std::vector<Run>& runs = laneRuns[l];
        runs.clear();
        if (volume) {
          const float tg0 = tr.tg0[i], tg1 = tr.tg1[i], tb0 = tr.tb0[i], tb1 = tr.tb1[i];
          ++st.rays;
          if (packets) ++st.packetRays;
          const float ta = std::max(tb0, tg0), tb = std::min(tb1, tg1);
          if (clip) {
            // The kept spans of the whole ray; the grid stays the whole ray's.
            clip->keptSpans(ray.o, ray.d, tg0, tg1, spans);
            float kept = 0;
            for (const RaySpan& sp : spans) kept += std::max(0.0f, std::min(sp.t1, tb) - std::max(sp.t0, ta));
            st.clippedSamples += uint64_t(std::max(0.0f, std::round((tb - ta - kept) / f.s.dt)));
          } else {
            spans.assign(1, RaySpan{tg0, tg1});
          }
          runsOf(f, ray, tg1, ta, tb, spans, runs);
        }
        const SurfaceHit* hits = nullptr;
        uint32_t hitCount = 0;
        if constexpr (Model::kHits) hits = tileHits[i].data(), hitCount = uint32_t(tileHits[i].size());
        packet.takeRay(l, ray, rays[pixel], hits, hitCount);
        r.run = 0;
        if (!nextRun(packet, l)) continue;  // nothing to add: the ray keeps its start
        r.pixel = pixel;
        break;
      }
    }
    if (!packet.active()) break;
    // Back to the refill once a lane is done while rays wait (measured against
    // refilling below half: bench_renderer); else until every lane is (then
    // the refill starts the next runs of a ray, if any).
    packet.march(next < pixels ? N : 1, st);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace farm
HWY_AFTER_NAMESPACE();

#endif  // FARM_RENDER_PACKET_MARCHER_INL_H_
