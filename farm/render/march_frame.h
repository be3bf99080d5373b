// What one frame's march is made of, on the scalar side (docs/rendering.md,
// "The inner loop"): the frame's setup, its volume access (volume_sampler.h),
// its model, and the scene effects a ray meets. The loop itself is
// packet_marcher-inl.h, written once over a SIMD width: the scalar reference
// is its width-1 instance, the packets its 4-, 8- and 16-lane ones.
//
// A model is what a piece of the ray adds up to: a colour image (point or
// pre-integrated classification, shaded or not, with surface hits or not) or
// N opacity maps at once (sample images, with depth layers or not).
// Its parameters live here; its arithmetic over lanes in
// marcher_model-inl.h. The frame's choices are template parameters, so an
// effect that is off has no code in the loop.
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
#include "farm/render/march_counters.h"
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
// alpha_f = 1 - (1 - alpha)^f, colour scaled with it (premultiplied). In
// double with libm, per lane: only pieces cut by an interval's ends take it.
inline StepSample shortened(StepSample s, double fraction) {
  if (!(s.alpha > 0) || fraction == 1.0) return s;
  const double a = s.alpha >= 1 ? 1.0 : -std::expm1(fraction * std::log1p(-s.alpha));
  const double k = a / s.alpha;
  return {float(s.r * k), float(s.g * k), float(s.b * k), a};
}

// The normalised values a piece is classified by: its midpoint (point) or its
// two ends (pre-integration).
struct PieceValues {
  float x = 0;           // midpoint
  float xf = 0, xb = 0;  // front and back ends
};

// --- classifications ---------------------------------------------------

// The transfer function at the piece's midpoint.
struct PointClassify {
  const TransferTable* tf;
  static constexpr bool kPreIntegrated = false;
  bool transparent(float x0, float x1) const { return tf->transparentOver(x0, x1); }
  StepSample at(const PieceValues& v, double fraction) const { return shortened(tf->lookup(v.x), fraction); }
};

// The segment from x_f to x_b integrated (preintegrated_table.h). Values
// outside [0, 1] are empty: P is constant there, so a piece that enters
// empty space integrates only its part inside the range.
struct PreIntegratedClassify {
  const TransferTable* tf;
  const PreIntegratedTable* pre;
  static constexpr bool kPreIntegrated = true;
  bool transparent(float x0, float x1) const { return tf->transparentOver(x0, x1); }
  // The scalar segment, for pieces cut by an interval's ends (libm's expm1).
  StepSample at(const PieceValues& v, double fraction) const {
    const PreIntegratedTable::Segment seg = pre->segment(v.xf, v.xb, pre->step() * fraction);
    if (!(seg.depth > 0)) return {0, 0, 0, 0};
    const double a = -std::expm1(-seg.depth);
    return {float(seg.color.r * a), float(seg.color.g * a), float(seg.color.b * a), a};
  }
};

// --- models: what the pieces add up to ----------------------------------

// The one light of a frame and its Blinn-Phong parameters, for shaded volume
// samples and surface hits alike (farm/shading/).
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
};

// A tap on the colour model's pieces, off: an observer that sees every piece
// the model composites (its index on the ray's grid, its values and its
// step colour and opacity) and keeps accumulators of its own along the same
// rays, from the same voxel reads. Off by default, and then it has no code in
// the loop. Issue 23's error estimate is meant to plug in here (a second
// accumulator of every other piece, i.e. step 2h); how: docs/rendering.md,
// "Taps". A tap type T provides `static constexpr bool kOn`, `struct Ray`
// (its per-pixel result, in the model's Ray) and, in vector code,
// a specialisation of TapLanes<DF, T> (marcher_model-inl.h).
struct NoTap {
  static constexpr bool kOn = false;
  struct Ray {};
};

// A colour image: premultiplied colour and transmittance, front to back.
// kShade: Blinn-Phong with the frame's light at every sample that adds
// opacity (the gradient of the reconstruction as the normal); `shadows`
// (non-null only when the job declares them) scales what comes from the
// light by the light volume's transmittance there. kSurfaces: the ray's
// surface hits are composited in t order with its pieces, shaded alike.
template <class Classify, bool kShade, bool kSurfaces = false, class Tap = NoTap>
struct ColorModel {
  // Colour in float (what the image keeps; each addition rounds by at most
  // 6e-8 of the sum), transmittance in double: it decides early
  // termination, and 1 - T of a thin medium is its opacity (rendering.md).
  struct Ray {
    float r = 0, g = 0, b = 0;
    double T = 1;
    typename Tap::Ray tap;
  };
  using TapType = Tap;
  static constexpr bool kPreIntegrated = Classify::kPreIntegrated;
  static constexpr bool kShaded = kShade;
  static constexpr bool kHits = kSurfaces;
  static constexpr bool kMaps = false;
  static constexpr bool kWithLayers = false;
  Classify cls;
  double stopT;  // 1 - early termination
  Lighting light;
  const LightVolume* shadows = nullptr;  // shadows of the scene light; null: none
  Gradient gradient = Gradient::CentralDifferences;  // with kShade: how the normal is taken
  bool transparent(float x0, float x1) const { return cls.transparent(x0, x1); }
  void assign(Ray& ray, const Ray& from) const { ray = from; }
};

// N opacity maps at once (sample images): one brick walk and one set of
// values per piece, an accumulator per map; a map stops at its own early
// termination, the ray when every map has. With kLayers also, per map, what a
// viewer needs to composite the maps in depth order (docs/explorer.md,
// "What a sample set stores"): the pieces whose opacity exceeds `runOpacity`
// (a piece cut short: that share of it) from the first one up to the next
// piece at or below it form the map's first run, and the run and the other
// pieces each keep their opacity and opacity-weighted depth (the piece's
// midpoint); every piece adds what it adds to the map's opacity (T alpha)
// times the hat weights of the neighbouring colour nodes, u = (x - node) *
// nodeScale clamped to [0, 1] (up) and -u clamped (down). Only pieces of
// non-zero opacity count, so a map skipped where it has none changes nothing.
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
  static constexpr bool kPreIntegrated = Classify::kPreIntegrated;
  static constexpr bool kShaded = false;
  static constexpr bool kHits = false;
  static constexpr bool kMaps = true;
  static constexpr bool kWithLayers = kLayers;
  using TapType = NoTap;
  const Classify* maps;  // one per map
  int count;
  double stopT;
  const float* nodes = nullptr;  // kLayers: one per map, normalised value
  float nodeScale = 1;
  double runOpacity = 0;  // of a piece

  Ray start() const {
    Ray ray;
    for (int i = 0; i < count; ++i) ray.T[i] = 1;
    if constexpr (kLayers)
      for (int i = 0; i < count; ++i) resetLayers(ray.layers, i);
    ray.live = count;
    return ray;
  }
  static void resetLayers(Layers& l, int i) {
    l.runT[i] = 1, l.runW[i] = l.runS[i] = l.restW[i] = l.restS[i] = l.up[i] = l.down[i] = 0, l.state[i] = 0;
  }
  // Map i's layers after a piece of opacity a > 0 (T before it, Tn after),
  // normalised value x, midpoint depth, `fraction` of a whole step: the one
  // arithmetic of every lane width.
  void addLayers(Layers& l, int i, double T, double a, double Tn, float x, float depth, double fraction) const {
    const double seen = T * a;  // what the piece adds to the map's opacity
    const bool above = a > (fraction == 1.0 ? runOpacity : runOpacity * fraction);
    if (l.state[i] == 0 && above) l.state[i] = 1;
    else if (l.state[i] == 1 && !above) l.state[i] = 2;
    const double d = double(depth);
    if (l.state[i] == 1) {
      l.runT[i] = Tn;
      l.runW[i] += a;
      l.runS[i] += a * d;
    } else {
      l.restW[i] += a;
      l.restS[i] += a * d;
    }
    const float u = (x - nodes[i]) * nodeScale;
    l.up[i] += seen * double(std::min(std::max(u, 0.0f), 1.0f));
    l.down[i] += seen * double(std::min(std::max(-u, 0.0f), 1.0f));
  }
  bool transparent(float x0, float x1) const {
    for (int i = 0; i < count; ++i)
      if (!maps[i].transparent(x0, x1)) return false;
    return true;
  }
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
};

// --- the frame -------------------------------------------------------------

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
  bool wholeBrickReach = false;  // RenderSettings::wholeBrickReach

  // How many voxels beyond its midpoint's brick a pre-integrated piece's ends
  // reach, per axis (half a step over the finest spacing, with slack for
  // float positions): BrickVolume::reachRange.
  int preIntegratedReach() const {
    const float h = 0.5f * dt / std::min({spacing.x, spacing.y, spacing.z});
    return int(std::ceil(h * 1.001f + 1e-3f));
  }
};

// True when every piece whose midpoint lies in the brick adds zero opacity
// (and skipping is on). A pre-integrated piece integrates the values between
// its ends, up to half a step beyond the brick: transparent where the brick's
// own range is and the range of what the ends can read (the volume's table
// per reach, up to a brick) is (docs/rendering.md, "Empty-space skipping").
template <class Access, class Model>
bool transparentBrickOf(const Access& vol, const Model& model, const Setup& s, const typename Access::Brick& ref) {
  if (!s.skipTransparent) return false;
  float lo, hi;
  vol.range(ref, lo, hi);
  if (!model.transparent(s.norm(lo), s.norm(hi))) return false;
  if constexpr (Model::kPreIntegrated) {
    // At most the 3 x 3 x 3 hull of bricks: it holds the ends of steps up to
    // 16 voxels, the most a job file allows (the slack makes 16 a reach of 9).
    // The hull's whole ranges, where the render asks for them, need no voxel read.
    const int reach = s.wholeBrickReach ? kBrickSize : std::min(s.preIntegratedReach(), kBrickSize);
    vol.reachRange(ref, reach, lo, hi);
    return model.transparent(s.norm(lo), s.norm(hi));
  }
  return true;
}

// The scene effects a ray meets (docs/effects.md), from what the job declares.
struct RayEffects {
  const ClipRegion* clip = nullptr;        // non-null only when the job clips
  const SurfaceScene* surfaces = nullptr;  // non-null only with surfaces (then the model's kHits)
  Bounds3f surfaceCell;                    // index space: whose surface hits this renderer composites
};

// One frame of one renderer: what the loop reads, for every width alike.
template <class Access, class Model>
struct Frame {
  Access vol;
  Model model;
  Setup s;
  const BrickIntervals* intervals = nullptr;  // SpaceSkipping::EmbreeBvh: march only the visible bricks' spans
  RayEffects fx;

  // True when every piece whose midpoint lies in the brick adds zero opacity
  // (and skipping is on): the brick table (packet_tables.h) says it per brick.
  bool transparentBrick(const typename Access::Brick& ref) const { return transparentBrickOf(vol, model, s, ref); }
};

}  // namespace farm::march
