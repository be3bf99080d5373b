// The scalar ray marcher: the reference inner loop (docs/rendering.md).
// Included by raycaster.cpp only: it is a template over
//   Access   the frame's volume (one time step or two blended) and its sampler,
//   Model    what a piece of the ray adds: a colour image (point or
//            pre-integrated classification, with or without shading) or N
//            opacity maps at once (sample images, with or without depth layers),
// so an effect that is off has no code in the loop.
//
// The loop walks the pieces of the global ray grid (ray_grid.h) inside one
// interval of the ray, takes those whose midpoint lies in an owned brick, jumps
// over bricks the classification makes transparent, and hands each piece's
// values to the model, which composites front to back and says when the ray
// is done.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/render/brick_intervals.h"
#include "farm/render/ray_grid.h"
#include "farm/render/render_stats.h"
#include "farm/render/volume_sampler.h"
#include "farm/scene/clip_region.h"
#include "farm/shading/blinn_phong.h"
#include "farm/shading/light.h"
#include "farm/shading/light_volume.h"
#include "farm/surfaces/surface_scene.h"
#include "farm/transfer/transfer_table.h"

namespace farm::march {

// Slab test of a ray against an index-space box; false when it misses.
inline bool clipRay(Vec3f o, Vec3f d, Vec3f lo, Vec3f hi, float& t0, float& t1) {
  t0 = 0;
  t1 = std::numeric_limits<float>::max();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    const float inv = 1.0f / d[a];
    float ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

// A step's colour and opacity for a piece of `fraction` of a full step:
// alpha_f = 1 - (1 - alpha)^f, colour scaled with it (premultiplied).
inline StepSample shortened(StepSample s, double fraction) {
  if (!(s.alpha > 0) || fraction == 1.0) return s;
  const double a = s.alpha >= 1 ? 1.0 : -std::expm1(fraction * std::log1p(-s.alpha));
  const double k = a / s.alpha;
  return {float(s.r * k), float(s.g * k), float(s.b * k), a};
}

// The normalised values a piece is classified by: its midpoint (point) or its
// two ends (pre-integration).
struct PieceValues {
  float x = 0;          // midpoint
  float xf = 0, xb = 0;  // front and back ends
};

// --- classifications ---------------------------------------------------

// The transfer function at the piece's midpoint.
struct PointClassify {
  const TransferTable* tf;
  static constexpr bool kPreIntegrated = false;
  bool transparent(float x0, float x1) const { return tf->transparentOver(x0, x1); }
  StepSample at(const PieceValues& v, double fraction) const { return shortened(tf->lookup(v.x), fraction); }
  Color straight(const PieceValues& v) const { return tf->color(v.x); }
};

// The segment from x_f to x_b integrated (preintegrated_table.h). Values
// outside [0, 1] are empty: P is constant there, so a piece that enters
// empty space integrates only its part inside the range.
struct PreIntegratedClassify {
  const TransferTable* tf;
  const PreIntegratedTable* pre;
  static constexpr bool kPreIntegrated = true;
  bool transparent(float x0, float x1) const { return tf->transparentOver(x0, x1); }
  StepSample at(const PieceValues& v, double fraction) const {
    const PreIntegratedTable::Segment seg = pre->segment(v.xf, v.xb, pre->step() * fraction);
    if (!(seg.depth > 0)) return {0, 0, 0, 0};
    const double a = -std::expm1(-seg.depth);
    return {float(seg.color.r * a), float(seg.color.g * a), float(seg.color.b * a), a};
  }
  Color straight(const PieceValues& v) const { return pre->segment(v.xf, v.xb, 1.0).color; }
};

// --- models: what the pieces add up to ----------------------------------

// The one light of a frame and its Blinn-Phong parameters, for shaded volume
// samples and surface hits alike (farm/shading/). The headlight with the
// default parameters is milestone 1's Phong, operation for operation.
struct Lighting {
  BlinnPhong model;
  bool sceneLight = false;
  Headlight head;
  DirectionalLight scene;
  static Lighting of(const LightSpec& spec) {
    Lighting l;
    l.model = BlinnPhong::of(spec);
    l.sceneLight = spec.kind == LightKind::Scene;
    l.head = headlightOf(spec);
    if (l.sceneLight) l.scene = directionalLightOf(spec);
    return l;
  }
  // `visibility` scales what comes from the light (shadows).
  Color shade(Color c, Vec3f normal, Vec3f rayDir, float visibility = 1.0f) const {
    return sceneLight ? model.shade(c, normal, rayDir, scene, visibility) : model.shade(c, normal, rayDir, head, visibility);
  }
};

// A colour image: premultiplied colour and transmittance, front to back, in double.
// With kShadows, what comes from the light is scaled by the light volume's
// transmittance at the sample or hit (shadows.h); shadowSamples counts the lookups.
template <class Classify, bool kShade, bool kShadows = false>
struct ColorModel {
  // Colour in float (what the image keeps; each addition rounds by at most
  // 6e-8 of the sum), transmittance in double: it decides early
  // termination, and 1 - T of a thin medium is its opacity (rendering.md).
  struct Ray {
    float r = 0, g = 0, b = 0;
    double T = 1;
  };
  Classify cls;
  double stopT;  // 1 - early termination
  Lighting light;
  const LightVolume* shadows = nullptr;  // with kShadows
  static constexpr bool kPreIntegrated = Classify::kPreIntegrated;
  bool transparent(float x0, float x1) const { return cls.transparent(x0, x1); }
  bool done(const Ray& ray) const { return ray.T <= stopT; }
  void assign(Ray& ray, const Ray& from) const { ray = from; }

  float visibility(Vec3f pIndex, RenderStats& st) const {
    if constexpr (kShadows) {
      ++st.shadowSamples;
      return shadows->visibility(pIndex);
    }
    return 1.0f;
  }

  // Adds one piece whose midpoint is at index-space `p`; `gradient()` is the
  // world-space gradient there. True when the ray has terminated.
  template <class Gradient>
  bool add(Ray& ray, const RayPiece& pc, const PieceValues& v, Gradient&& gradient, Vec3f dirWorld, Vec3f p,
           RenderStats& st) const {
    const StepSample s = cls.at(v, pc.fraction);
    if (s.alpha <= 0) return false;
    float r = s.r, g = s.g, b = s.b;
    if constexpr (kShade) {
      ++st.gradients;
      const Color sc = light.shade(cls.straight(v), gradient(), dirWorld, visibility(p, st));
      r = float(sc.r * s.alpha);
      g = float(sc.g * s.alpha);
      b = float(sc.b * s.alpha);
    }
    const float T = float(ray.T);
    ray.r += T * r;
    ray.g += T * g;
    ray.b += T * b;
    ray.T -= ray.T * s.alpha;
    return ray.T <= stopT;
  }

  // Adds a surface crossing (always shaded: a surface has a normal). True when
  // the ray has terminated (an opaque crossing, or early termination).
  bool addSurface(Ray& ray, const SurfaceHit& hit, Vec3f dirWorld, Vec3f p, RenderStats& st) const {
    const Color c = light.shade(hit.color, hit.normal, dirWorld, visibility(p, st));
    const double a = hit.opacity;
    ray.r += float(ray.T * double(c.r) * a);
    ray.g += float(ray.T * double(c.g) * a);
    ray.b += float(ray.T * double(c.b) * a);
    ray.T -= ray.T * a;
    return !(ray.T > stopT) || a >= 1.0;
  }
};

// N opacity maps at once (sample images): one brick walk and one set of
// values per piece, an accumulator per map; a map stops at its own early
// termination, the ray when every map has. With kLayers also, per map, what a
// viewer needs to composite the maps in depth order (docs/explorer.md,
// "Layers"): the pieces whose opacity exceeds `runOpacity` (a piece cut short:
// the same share of it) from the first one
// up to the next piece at or below it form the map's first run, and the run
// and the other pieces each keep their opacity and opacity-weighted depth
// (the piece's midpoint); every piece adds what it adds to the map's opacity
// (T alpha) times the hat weights of the neighbouring colour nodes, u = (x -
// node) * nodeScale clamped to [0, 1] (up) and -u clamped (down): the colour
// the map's material shows between the nodes, as the farm's render weighs it.
// Only pieces of non-zero opacity count, so a map skipped where it has none
// changes nothing.
template <class Classify, bool kLayers>
struct MapsModel {
  static constexpr int kMaxMaps = 64;
  struct Layers {
    double runT[kMaxMaps];  // transmittance where the first run ends (1 before it)
    double runW[kMaxMaps], runS[kMaxMaps];    // sum of opacity, of opacity * depth, in the first run
    double restW[kMaxMaps], restS[kMaxMaps];  // the same over the other pieces
    double up[kMaxMaps], down[kMaxMaps];      // sum of T * opacity * hat weight of the next, the previous node
    int32_t state[kMaxMaps];                  // 0 before the first run, 1 in it, 2 after
  };
  struct NoLayers {};
  struct Ray {
    double T[kMaxMaps];
    int live;
    std::conditional_t<kLayers, Layers, NoLayers> layers;
  };
  const Classify* maps;  // one per map
  int count;
  double stopT;
  const float* nodes = nullptr;  // kLayers: one per map, normalised value
  float nodeScale = 1;
  double runOpacity = 0;  // of a piece
  static constexpr bool kPreIntegrated = Classify::kPreIntegrated;
  static constexpr bool kWithLayers = kLayers;

  Ray start() const {
    Ray ray;
    for (int i = 0; i < count; ++i) ray.T[i] = 1;
    if constexpr (kLayers) {
      Layers& l = ray.layers;
      for (int i = 0; i < count; ++i)
        l.runT[i] = 1, l.runW[i] = l.runS[i] = l.restW[i] = l.restS[i] = l.up[i] = l.down[i] = 0, l.state[i] = 0;
    }
    ray.live = count;
    return ray;
  }
  bool transparent(float x0, float x1) const {
    for (int i = 0; i < count; ++i)
      if (!maps[i].transparent(x0, x1)) return false;
    return true;
  }
  bool done(const Ray& ray) const { return ray.live == 0; }
  // ray = from, the maps in use only: a whole Ray is kMaxMaps.
  void assign(Ray& ray, const Ray& from) const {
    std::copy_n(from.T, count, ray.T);
    if constexpr (kLayers) {
      Layers& l = ray.layers;
      const Layers& f = from.layers;
      std::copy_n(f.runT, count, l.runT), std::copy_n(f.runW, count, l.runW), std::copy_n(f.runS, count, l.runS);
      std::copy_n(f.restW, count, l.restW), std::copy_n(f.restS, count, l.restS);
      std::copy_n(f.up, count, l.up), std::copy_n(f.down, count, l.down), std::copy_n(f.state, count, l.state);
    }
    ray.live = from.live;
  }

  bool addSurface(Ray&, const SurfaceHit&, Vec3f, Vec3f, RenderStats&) const { return false; }  // maps are data

  template <class Gradient>
  bool add(Ray& ray, const RayPiece& pc, const PieceValues& v, Gradient&&, Vec3f, Vec3f, RenderStats&) const {
    for (int i = 0; i < count; ++i) {
      double& T = ray.T[i];
      if (T <= stopT) continue;  // this map has terminated
      const StepSample s = maps[i].at(v, pc.fraction);
      if (s.alpha <= 0) continue;
      const double seen = T * s.alpha;  // what the piece adds to the map's opacity
      T -= seen;
      if constexpr (kLayers) {
        Layers& l = ray.layers;
        // A piece cut short by an interval's end is judged by its length's share of the threshold.
        const bool above = s.alpha > (pc.fraction == 1.0 ? runOpacity : runOpacity * pc.fraction);
        if (l.state[i] == 0 && above) l.state[i] = 1;
        else if (l.state[i] == 1 && !above) l.state[i] = 2;
        const double depth = double(pc.mid());
        if (l.state[i] == 1) {
          l.runT[i] = T;
          l.runW[i] += s.alpha;
          l.runS[i] += s.alpha * depth;
        } else {
          l.restW[i] += s.alpha;
          l.restS[i] += s.alpha * depth;
        }
        const float u = (v.x - nodes[i]) * nodeScale;
        l.up[i] += seen * double(std::min(std::max(u, 0.0f), 1.0f));
        l.down[i] += seen * double(std::min(std::max(-u, 0.0f), 1.0f));
      }
      if (T <= stopT) --ray.live;
    }
    return ray.live == 0;
  }
};

// --- the march -------------------------------------------------------------

// Everything fixed for one frame and one renderer.
struct Setup {
  Vec3f spacing;         // world size of a voxel
  Vec3f centresHi;       // dims - 1: samples are clamped to the voxel centres [0, dims - 1]
  Bounds3f domain;       // the index domain [-1/2, dims - 1/2]
  Bounds3i owned;        // bricks this renderer owns
  Bounds3f ownedRegion;  // their pieces' midpoints' region in index space
  float dt;              // world step
  bool skipTransparent;  // false: SpaceSkipping::None, every brick is sampled
  Normalisation norm;    // value -> normalised value
};

// The scene effects a ray meets (docs/effects.md), from what the job declares.
struct RayEffects {
  const ClipRegion* clip = nullptr;        // non-null only when the job clips
  const SurfaceScene* surfaces = nullptr;  // non-null only with surfaces (then kSurfaces)
  Bounds3f surfaceCell;                    // index space: whose surface hits this renderer composites
};

// A ray's surface hits in its renderer's cell, composited in t order with the
// volume's pieces: a hit before a piece's midpoint goes first.
struct RayHits {
  const std::vector<SurfaceHit>* hits = nullptr;
  size_t next = 0;
  bool pending(float t) const { return next < hits->size() && (*hits)[next].t < t; }
};

template <class Access, class Model, bool kSurfaces = false>
struct Marcher {
  Access vol;
  Model model;
  Setup s;
  const BrickIntervals* intervals = nullptr;  // null: skip transparent bricks by jumping over them
  RayEffects fx;

  // March one ray given in index space: p(t) = o + t d, t in world units
  // (`world` is the same ray in world space, for the surface query).
  void march(Vec3f o, Vec3f d, const Ray& world, typename Model::Ray& ray, RenderStats& st) const {
    const Vec3f dirWorld = world.direction;
    RayHits hits;
    if constexpr (kSurfaces) {
      // This renderer's cell of the ray: its bricks, extended to infinity at
      // the domain's faces, so that geometry beyond the volume has one owner.
      thread_local std::vector<SurfaceHit> found;
      float c0, c1;
      found.clear();
      if (clipRay(o, d, fx.surfaceCell.lo, fx.surfaceCell.hi, c0, c1)) fx.surfaces->intersect(world, c0, c1, found, st);
      hits.hits = &found;
    }
    float tg0, tg1, tb0, tb1;  // the whole volume (defines the global grid) and this renderer's region
    const bool volume = clipRay(o, d, s.domain.lo, s.domain.hi, tg0, tg1) &&
                        clipRay(o, d, s.ownedRegion.lo, s.ownedRegion.hi, tb0, tb1);
    bool done = false;
    if (volume) {
      ++st.rays;
      const RayGrid grid(tg0, s.dt);
      const float ta = std::max(tb0, tg0), tb = std::min(tb1, tg1);
      if (fx.clip) {
        // The kept spans of the whole ray; the grid stays the whole ray's.
        thread_local std::vector<RaySpan> spans;
        fx.clip->keptSpans(o, d, tg0, tg1, spans);
        float kept = 0;
        for (const RaySpan& sp : spans) {
          kept += std::max(0.0f, std::min(sp.t1, tb) - std::max(sp.t0, ta));
          if (!done && sp.t1 > ta && sp.t0 < tb)
            done = marchInterval(o, d, dirWorld, grid, sp.t0, sp.t1, std::max(ta, sp.t0), std::min(tb, sp.t1), ray, hits, st);
        }
        st.clippedSamples += uint64_t(std::max(0.0f, std::round((tb - ta - kept) / s.dt)));
      } else {
        done = marchInterval(o, d, dirWorld, grid, tg0, tg1, ta, tb, ray, hits, st);
      }
    }
    if constexpr (kSurfaces) {
      // Hits behind the last piece (or outside the volume).
      while (!done && hits.next < hits.hits->size()) done = addHit(o, d, dirWorld, ray, hits, st);
    }
  }

  // The pieces of [a, b] whose midpoints may lie in the owned part [ta, tb].
  // True when the ray has terminated.
  bool marchInterval(Vec3f o, Vec3f d, Vec3f dirWorld, const RayGrid& grid, float a, float b, float ta, float tb,
                     typename Model::Ray& ray, RayHits& hits, RenderStats& st) const {
    const int64_t ka = grid.firstSegment(a), kb = grid.lastSegment(a, b);
    const int64_t k0 = std::max(ka, grid.firstFrom(ta)), k1 = std::min(kb, grid.lastUpTo(tb));
    if (intervals == nullptr) return marchRange(o, d, dirWorld, grid, a, b, ka, kb, k0, k1, ray, hits, st);
    // Only the spans where the BVH of non-transparent bricks says there is something.
    thread_local std::vector<std::pair<float, float>> spans;
    intervals->intersect(o, d, ta, tb, spans);
    int64_t kNext = k0;
    for (const auto& [s0, s1] : spans) {
      const int64_t from = std::max(kNext, grid.firstFrom(s0));
      const int64_t to = std::min(k1, grid.lastUpTo(s1));
      if (from > to) continue;
      if (marchRange(o, d, dirWorld, grid, a, b, ka, kb, from, to, ray, hits, st)) return true;
      kNext = to + 1;
    }
    return false;
  }

  // True when every piece whose midpoint lies in the brick adds zero opacity
  // (and skipping is on). The packet marcher's brick table says the same.
  bool transparentBrick(const typename Access::Brick& ref) const {
    float lo, hi;
    // A pre-integrated piece reaches half a step into the neighbours.
    if constexpr (Model::kPreIntegrated) vol.dilatedRange(ref, lo, hi);
    else vol.range(ref, lo, hi);
    return s.skipTransparent && model.transparent(s.norm(lo), s.norm(hi));
  }

  // Pieces k..kEnd of the interval [a, b] (whose first and last segments are
  // ka and kb). Each piece is classified by the brick of its own clamped
  // midpoint, so ownership is exact whatever rounding does at brick and box
  // faces; transparent bricks are jumped over to their exit.
  bool marchRange(Vec3f o, Vec3f d, Vec3f dirWorld, const RayGrid& grid, float a, float b, int64_t ka, int64_t kb,
                  int64_t k, int64_t kEnd, typename Model::Ray& ray, RayHits& hits, RenderStats& st) const {
    uint64_t samples = 0, skipped = 0, visited = 0;
    Vec3i current{-1, -1, -1};
    typename Access::Brick ref{};
    bool transparent = true, terminated = false;
    // Pre-integration: the back value of the last piece, the front of the next when they touch.
    float lastEnd = -std::numeric_limits<float>::infinity(), lastValue = 0;
    for (; k <= kEnd; ++k) {
      const RayPiece pc = (k == ka || k == kb) ? grid.piece(k, a, b) : RayPiece{grid.segmentStart(k), grid.dt, 1.0};
      if (!(pc.length > 0)) continue;
      const Vec3f p = clampToVoxelCentres(o + d * pc.mid(), s.centresHi);
      const CellPoint c = CellPoint::ofNonNegative(p);
      const Vec3i bc = c.brick();
      if (bc != current) {
        if (!s.owned.contains(bc)) continue;  // another renderer's piece
        current = bc;
        ref = vol.brick(bc);
        transparent = transparentBrick(ref);
        if (transparent) {
          ++skipped;  // exact: every piece in it adds zero opacity
          // Jump to the last piece before the brick's exit; it is re-examined.
          const Bounds3f region = vol.info().sampleRegion({bc, bc + Vec3i{1, 1, 1}});
          float e0, e1;
          if (clipRay(o, d, region.lo, region.hi, e0, e1))
            k = std::max(k, int64_t(std::floor((e1 - grid.t0) / grid.dt - 0.5f)) - 1);
          continue;
        }
        ++visited;
      }
      if constexpr (kSurfaces) {
        // Surface crossings before this piece (also those in skipped bricks) go first.
        bool stop = false;
        while (!stop && hits.pending(pc.mid())) stop = addHit(o, d, dirWorld, ray, hits, st);
        if (stop) {
          terminated = true;
          break;
        }
      }
      if (transparent) continue;
      PieceValues v;
      if constexpr (Model::kPreIntegrated) {
        v.xf = pc.start == lastEnd ? lastValue : valueAt(o, d, pc.start);
        v.xb = valueAt(o, d, pc.end());
        v.x = 0.5f * (v.xf + v.xb);
        lastEnd = pc.end();
        lastValue = v.xb;
      } else {
        v.x = s.norm(vol.sample(ref, c));
      }
      ++samples;
      const auto gradient = [&] {
        return Vec3f{(vol.anywhere(p + Vec3f{1, 0, 0}) - vol.anywhere(p - Vec3f{1, 0, 0})) / s.spacing.x,
                     (vol.anywhere(p + Vec3f{0, 1, 0}) - vol.anywhere(p - Vec3f{0, 1, 0})) / s.spacing.y,
                     (vol.anywhere(p + Vec3f{0, 0, 1}) - vol.anywhere(p - Vec3f{0, 0, 1})) / s.spacing.z};
      };
      if (model.add(ray, pc, v, gradient, dirWorld, p, st)) {
        terminated = true;
        break;
      }
    }
    st.samples += samples;
    st.bricksSkipped += skipped;
    st.bricksVisited += visited;
    if constexpr (Access::kBlend) st.blendedSamples += samples;
    if (terminated) ++st.raysTerminatedEarly;
    return terminated;
  }

  // Composites the next surface hit; true when the ray has terminated.
  bool addHit(Vec3f o, Vec3f d, Vec3f dirWorld, typename Model::Ray& ray, RayHits& hits, RenderStats& st) const {
    const SurfaceHit& h = (*hits.hits)[hits.next++];
    return model.addSurface(ray, h, dirWorld, o + d * h.t, st);
  }

  // The normalised value at ray distance t (clamped into the voxel centres).
  float valueAt(Vec3f o, Vec3f d, float t) const {
    return s.norm(vol.anywhere(clampToVoxelCentres(o + d * t, s.centresHi)));
  }
};

}  // namespace farm::march
